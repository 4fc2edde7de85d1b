"""Markdown table of the Table 1 ablation with ImageNet-only and distilled streams.

Reads ``DIR/<run>/summary.json`` written by ``evaluate`` (one run per configuration, e.g.
``imagenet_rgb_depth``, ``distilled_rgb_depth``) and prints success rate / AUC pooled over all
sequences, over the colour-weak scenes and per colour-weak scene, with the median ms per frame.

    python scripts/distill_table.py DIR
"""
import json
import sys
from pathlib import Path

COLOUR_WEAK = ('dim_light', 'camouflage', 'motion_blur')
ROWS = [('imagenet', 'rgb'), ('imagenet', 'rgb_depth'), ('distilled', 'rgb_depth'),
        ('imagenet', 'rgb_depth_correlated'), ('distilled', 'rgb_depth_correlated'),
        ('imagenet', 'all'), ('distilled', 'all')]
LABELS = {'rgb': '[rgb]', 'rgb_depth': '[rgb, depth]',
          'rgb_depth_correlated': '[rgb, depth, correlated]', 'all': 'all four'}


def pooled(sequences: dict, names) -> tuple[float, float]:
    """Frame-weighted SR and AUC (%) over the named sequences."""
    seqs = [sequences[n] for n in names if n in sequences]
    frames = sum(s['frames'] for s in seqs)
    return tuple(100 * sum(s[k] * s['frames'] for s in seqs) / frames
                 for k in ('success_rate', 'auc'))


def table(folder: Path) -> str:
    head = ('| streams | weights | SR all | AUC all | SR colour-weak | AUC colour-weak | '
            + ' | '.join(f'SR {n}' for n in COLOUR_WEAK) + ' | ms/frame |')
    rows = [head, '|' + '---|' * 2 + '---:|' * (5 + len(COLOUR_WEAK))]
    for weights, mods in ROWS:
        path = folder / f'{weights}_{mods}' / 'summary.json'
        if not path.is_file():
            continue
        s = json.loads(path.read_text())
        seqs, allm = s['sequences'], s['overall']
        weak = pooled(seqs, COLOUR_WEAK)
        per = [f'{100 * seqs[n]["success_rate"]:.1f}' if n in seqs else '-' for n in COLOUR_WEAK]
        rows.append(f'| {LABELS[mods]} | {weights} | {100 * allm["success_rate"]:.1f} | '
                    f'{100 * allm["auc"]:.1f} | {weak[0]:.1f} | {weak[1]:.1f} | '
                    + ' | '.join(per) + f' | {allm["stages_ms"]["total"]:.0f} |')
    return '\n'.join(rows)


if __name__ == '__main__':
    print(table(Path(sys.argv[1])))
