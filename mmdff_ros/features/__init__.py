# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT
