# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Print the markdown table of every parameter of config/tracker.yaml (for the README)."""
from mmdff_ros.params import applies, load_params, parameter_descriptions

# mmdff_ros.params.applies -> the README's wording
CHANGE = {'restart': 'read-only', 'next init': 'next init', 'next frame': 'next frame'}


def params_table() -> str:
    docs = parameter_descriptions()
    rows = ['| parameter | default | change at run time | meaning |', '|---|---|---|---|']
    for name, value in load_params().flat().items():
        shown = ('`' + repr(value) + '`') if value != '' else "`''`"
        rows.append(f'| `{name}` | {shown} | {CHANGE[applies(name)]} | '
                    f'{docs.get(name, "").replace("|", "/")} |')
    return '\n'.join(rows)


if __name__ == '__main__':
    print(params_table())
