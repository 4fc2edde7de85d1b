# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Markdown table of the Table 1 ablation with ImageNet-only and distilled streams.

Reads ``DIR/<run>/summary.json`` written by ``evaluate`` (one run per configuration, e.g.
``imagenet_rgb_depth``, ``distilled_rgb_depth``) in each DIR, merges the sequences of all DIRs and
prints success rate / AUC pooled (frame-weighted) over all sequences, over the colour-weak scenes
(all seeds) and per colour-weak scene, with the median ms per frame (first DIR).

    python scripts/distill_table.py DIR [DIR ...]
"""
import json
from pathlib import Path
import sys

COLOUR_WEAK = ('dim_light', 'camouflage', 'motion_blur')
ROWS = [('imagenet', 'rgb'), ('imagenet', 'rgb_depth'), ('distilled', 'rgb_depth'),
        ('imagenet', 'rgb_depth_correlated'), ('distilled', 'rgb_depth_correlated'),
        ('imagenet', 'all'), ('distilled', 'all')]
LABELS = {'rgb': '[rgb]', 'rgb_depth': '[rgb, depth]',
          'rgb_depth_correlated': '[rgb, depth, correlated]', 'all': 'all four'}


def pooled(sequences: dict, names=None) -> tuple[float, float]:
    """Frame-weighted SR and AUC (%) over the sequences named ``names*`` (None: all)."""
    seqs = [s for n, s in sequences.items()
            if names is None or any(n == w or n.startswith(w + '_seed') for w in names)]
    frames = sum(s['frames'] for s in seqs)
    if not frames:
        return float('nan'), float('nan')
    return tuple(100 * sum(s[k] * s['frames'] for s in seqs) / frames
                 for k in ('success_rate', 'auc'))


def table(folders) -> str:
    head = ('| streams | weights | SR all | AUC all | SR colour-weak | AUC colour-weak | '
            + ' | '.join(f'SR / AUC {n}' for n in COLOUR_WEAK) + ' | ms/frame |')
    rows = [head, '|' + '---|' * 2 + '---:|' * (5 + len(COLOUR_WEAK))]
    for weights, mods in ROWS:
        paths = [Path(f) / f'{weights}_{mods}' / 'summary.json' for f in folders]
        if not all(p.is_file() for p in paths):
            continue
        runs = [json.loads(p.read_text()) for p in paths]
        seqs = {n: m for s in runs for n, m in s['sequences'].items()}
        every, weak = pooled(seqs), pooled(seqs, COLOUR_WEAK)
        per = ['{:.1f} / {:.1f}'.format(*pooled(seqs, [n])) for n in COLOUR_WEAK]
        rows.append(f'| {LABELS[mods]} | {weights} | {every[0]:.1f} | {every[1]:.1f} | '
                    f'{weak[0]:.1f} | {weak[1]:.1f} | ' + ' | '.join(per)
                    + f' | {runs[0]["overall"]["stages_ms"]["total"]:.0f} |')
    return '\n'.join(rows)


if __name__ == '__main__':
    print(table(sys.argv[1:]))
