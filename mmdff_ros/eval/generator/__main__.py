# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""``python -m mmdff_ros.eval.generator``: write the generated set (``generate_sequences``)."""
from . import main

main()
