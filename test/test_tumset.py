# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""real_set's TUM-layout source (Bonn RGB-D Dynamic): lists, pairing, depth scale, conversion."""

import cv2
from mmdff_ros.eval import datasets as D
from mmdff_ros.eval import realset as R
from mmdff_ros.eval import realsources as S
from mmdff_ros.eval import tumset as T
import numpy as np
import pytest
from test_realset import write_source_sums
import yaml

SEEDS = (0, 1, 2)


def test_read_list_skips_comments_and_refuses_bad_lines():
    text = '# color images\n# timestamp filename\n1.5 rgb/1.5.png\n\n2.25 rgb/2.25.png  # late\n'
    assert T.read_list(text) == [(1.5, 'rgb/1.5.png'), (2.25, 'rgb/2.25.png')]
    with pytest.raises(T.TumError, match='rgb.txt:2: expected'):
        T.read_list('1.0 rgb/1.png\nrgb/2.png\n', 'rgb.txt')


def test_associate_takes_the_nearest_depth_within_the_limit():
    colour = [10.000, 10.033, 10.067, 10.100, 10.200]
    depth = [10.090, 9.995, 10.040, 10.130]          # not sorted: indices are into this list
    # 10.067 is 27 ms from 10.040 and 23 ms from 10.090: none within 20 ms
    assert T.associate(colour, depth) == [1, 2, None, 0, None]
    assert T.associate(colour, depth, max_difference=0.03)[2] == 0
    assert T.associate(colour, []) == [None] * 5


@pytest.mark.parametrize('seed', SEEDS)
def test_depth_metres_undoes_the_5000_scale(seed):
    rng = np.random.default_rng(seed)
    raw = rng.integers(0, 40000, (48, 64)).astype(np.uint16)
    raw[:4] = 0
    ok, png = cv2.imencode('.png', raw)
    metres = T.depth_metres(png.tobytes())
    assert np.allclose(metres, raw / 5000.0) and (metres[:4] == 0).all()
    # and on into the converted format: uint16 mm
    assert np.array_equal(R.to_millimetres(metres), np.round(raw / 5.0).astype(np.uint16))
    ok, grey = cv2.imencode('.png', (raw >> 8).astype(np.uint8))
    with pytest.raises(T.TumError, match='not a 16-bit'):
        T.depth_metres(grey.tobytes(), 'depth/x.png')


def _tum_source(root, rng):
    """Write a TUM folder: 4 colour frames, depth 10 ms before each, one listed depth missing."""
    folder = root / 'crowd'
    (folder / 'rgb').mkdir(parents=True)
    (folder / 'depth').mkdir()
    colour_stamps = [100.0, 100.0335, 100.067, 100.1005]
    depth_stamps = [s - 0.010 for s in colour_stamps]
    colours, raws = [], []
    for t in colour_stamps:
        rgb = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
        cv2.imwrite(str(folder / 'rgb' / f'{t:.4f}.png'), rgb[..., ::-1])
        colours.append(rgb)
    for t in depth_stamps:
        raw = rng.integers(1000, 30000, (48, 64)).astype(np.uint16)
        cv2.imwrite(str(folder / 'depth' / f'{t:.4f}.png'), raw)
        raws.append(raw)
    # the third frame's depth (10 ms before) is listed but not in the source; one 13 ms after is
    (folder / 'depth' / f'{depth_stamps[2]:.4f}.png').unlink()
    late = rng.integers(1000, 30000, (48, 64)).astype(np.uint16)
    cv2.imwrite(str(folder / 'depth' / 'late.png'), late)
    raws[2] = late
    (folder / 'rgb.txt').write_text('# color images\n' + ''.join(
        f'{t:.4f} rgb/{t:.4f}.png\n' for t in colour_stamps))
    (folder / 'depth.txt').write_text('# depth maps\n' + ''.join(
        f'{t:.4f} depth/{t:.4f}.png\n' for t in depth_stamps) + '100.0800 depth/late.png\n')
    return colours, raws


def _bonn_data(data, source, frames=(2, 3, 4)):
    folder = data / 'people'
    folder.mkdir(parents=True)
    spec = {'source': 'bonn', 'repository': 'someone/bonn', 'commit': 'b' * 40, 'fps': 30.0,
            'folder': 'crowd', 'frames': list(frames)}
    (folder / 'sequence.yaml').write_text(yaml.safe_dump(spec))
    D.write_groundtruth(folder / 'groundtruth.txt',
                        [(1.0, 2.0, 30.0, 40.0)] * (len(frames) - 1) + [None])
    (folder / 'feet.txt').write_text('1\n0\nnan\n'[:2 * len(frames) + 1])
    write_source_sums(data, source, 'bonn')
    return folder


@pytest.mark.parametrize('seed', SEEDS)
def test_convert_a_tum_folder_pairs_by_time_and_scales_depth(tmp_path, seed):
    rng = np.random.default_rng(seed)
    source = tmp_path / 'source'
    colours, raws = _tum_source(source, rng)
    folder = _bonn_data(tmp_path / 'data', source)
    out = R.convert(folder, tmp_path / 'out', {'bonn': source}, check_frames=False)
    seq = D.load_sequence(out)
    assert len(seq) == 3 and seq.groundtruth[-1] is None
    frames = list(seq.frames())
    for frame, rgb, raw in zip(frames, colours[1:], raws[1:]):
        assert np.array_equal(frame.color, rgb)
        assert np.allclose(frame.depth, np.round(raw / 5.0) * 0.001)   # 1/5000 m -> mm
    # frame 3's nearest listed depth is absent from the source: the present one 13 ms later is used
    assert np.allclose(frames[1].depth, np.round(raws[2] / 5.0) * 0.001)
    assert [f.stamp for f in frames] == pytest.approx([0.0, 0.0335, 0.067])   # from rgb.txt
    assert frames[0].intrinsics == D.Intrinsics(*T.BONN_INTRINSICS)
    assert (out / 'feet.txt').read_text() == (folder / 'feet.txt').read_text()
    (folder / 'frames.sha256').write_text((out / 'frames.sha256').read_text())
    assert R.convert(folder, tmp_path / 'again', {'bonn': source}).is_dir()


def test_a_listed_frame_without_depth_in_time_is_refused(tmp_path):
    source = tmp_path / 'source'
    _tum_source(source, np.random.default_rng(3))
    # 40 ms after the last colour frame: no depth within 20 ms
    (source / 'crowd' / 'rgb.txt').write_text(
        (source / 'crowd' / 'rgb.txt').read_text() + '100.1400 rgb/100.1005.png\n')
    folder = _bonn_data(tmp_path / 'data', source, frames=(1, 5))
    with pytest.raises(T.TumError, match='colour frame 5 .* no depth within 0.02 s'):
        R.convert(folder, tmp_path / 'out', {'bonn': source}, check_frames=False)


def test_without_a_local_source_bonn_files_come_from_github_at_the_commit(tmp_path, monkeypatch):
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'cache'))
    source = tmp_path / 'source'
    _tum_source(source, np.random.default_rng(5))
    folder = _bonn_data(tmp_path / 'data', source)
    asked = []

    class Response:

        def __init__(self, url):
            asked.append(url)
            self.data = (source / url.split('/' + 'b' * 40 + '/', 1)[1]).read_bytes()

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def read(self):
            return self.data
    monkeypatch.setattr(S.urllib.request, 'urlopen', lambda url, timeout: Response(url))
    out = R.convert(folder, tmp_path / 'out', {}, check_frames=False)
    assert len(D.load_sequence(out)) == 3
    assert f'https://raw.githubusercontent.com/someone/bonn/{"b" * 40}/crowd/rgb.txt' in asked
    assert not [u for u in asked if u.endswith(f'{100.057:.4f}.png')]   # the missing file
