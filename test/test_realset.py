# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""real_set: MAT-files, depth registration, conversion of a source folder, the committed set."""
import hashlib
from pathlib import Path
import struct
import zlib

import cv2
from mmdff_ros.eval import datasets as D
from mmdff_ros.eval import labelling as L
from mmdff_ros.eval import realset as R
from mmdff_ros.eval import realsources as S
import numpy as np
import pytest
import visp
import yaml

SEEDS = (0, 1, 2)

# ----------------------------------------------------------------------------- MAT-files
# A writer for the few MAT v5 elements the PIV files use (the format's own documentation:
# 8-byte tags, 8-byte alignment, column-major data), so the reader is tested against files whose
# content is known.

_CLASS = {np.dtype('float64'): (6, 9), np.dtype('uint16'): (11, 4)}  # mx class, mi type


def _element(mi_type, payload):
    return struct.pack('<II', mi_type, len(payload)) + payload + b'\0' * (-len(payload) % 8)


def _matrix(name, value):
    if isinstance(value, dict):
        length = 32
        names = b''.join(k.encode().ljust(length, b'\0') for k in value)
        body = (_element(6, struct.pack('<II', 2, 0)) + _element(5, struct.pack('<ii', 1, 1))
                + _element(1, name.encode()) + struct.pack('<HHi', 5, 4, length)
                + _element(1, names) + b''.join(_matrix('', v) for v in value.values()))
        return _element(14, body)
    value = np.asarray(value)
    mx, mi = _CLASS[value.dtype]
    return _element(14, _element(6, struct.pack('<II', mx, 0))
                    + _element(5, struct.pack(f'<{value.ndim}i', *value.shape))
                    + _element(1, name.encode()) + _element(mi, value.tobytes(order='F')))


def write_mat(variables, compress=False):
    head = b'MATLAB 5.0 MAT-file, written by test_realset'.ljust(116) + b'\0' * 8
    head += struct.pack('<H', 0x0100) + b'IM'
    body = b''
    for name, value in variables.items():
        element = _matrix(name, value)
        body += struct.pack('<II', 15, len(zlib.compress(element))) + zlib.compress(element) \
            if compress else element
    return head + body


@pytest.mark.parametrize('compress', (False, True))
def test_read_mat_arrays_and_structs(compress):
    depth = np.arange(12, dtype=np.uint16).reshape(3, 4) * 1000
    k = np.array([[500.0, 0, 320.5], [0, 501.0, 240.5], [0, 0, 1]])
    out = S.read_mat(write_mat({'depth_array': depth,
                                'cam_params': {'Kdepth': k, 'T': np.array([[0.1], [0.0], [0.0]])}},
                               compress))
    assert out['depth_array'].dtype == np.uint16 and np.array_equal(out['depth_array'], depth)
    assert np.array_equal(out['cam_params']['Kdepth'], k)
    assert out['cam_params']['T'].shape == (3, 1) and out['cam_params']['T'][0, 0] == 0.1


def test_read_mat_refuses_other_files():
    with pytest.raises(R.RealSetError, match='not a MATLAB 5.0'):
        S.read_mat(b'\x89PNG' + b'\0' * 200)


# ----------------------------------------------------------------------------- registration

@pytest.mark.parametrize('seed', SEEDS)
def test_register_depth_moves_a_plane_by_the_baseline(seed):
    rng = np.random.default_rng(seed)
    z, f, shift_m = rng.uniform(1.0, 4.0), rng.uniform(400, 600), rng.uniform(0.01, 0.05)
    k = np.array([[f, 0, 80.0], [0, f, 60.0], [0, 0, 1]])
    depth = np.full((120, 160), z)
    depth[50:70, 70:90] = 0.0   # a hole travels with the pixels
    out = S.register_depth(depth, k, k, np.eye(3), np.array([shift_m, 0, 0]), (120, 160))
    px = f * shift_m / z   # a point moved by +t in x lands px further right
    assert (out[20, int(np.ceil(px)) + 1:] == pytest.approx(z))
    hole = np.nonzero(out[60] == 0)[0]
    hole = hole[(hole > 20) & (hole < 140)]
    assert hole.min() == pytest.approx(70 + px, abs=1)
    assert hole.max() == pytest.approx(89 + px, abs=1)
    assert (out[:, :int(np.floor(px))] == 0).all()   # nothing lands left of the shifted border


def test_register_depth_keeps_the_nearest_surface():
    k = np.array([[100.0, 0, 10], [0, 100.0, 10], [0, 0, 1]])
    depth = np.full((20, 20), 2.0)
    depth[:, 10] = 1.0
    # a baseline of 1 cm moves the near column by 1 px and the far wall by 0.5 px: both cover
    # column 11, where the near one must win
    out = S.register_depth(depth, k, k, np.eye(3), np.array([0.01, 0, 0]), (20, 20))
    assert out[5, 11] == 1.0


# ----------------------------------------------------------------------------- conversion

def _piv_source(root, rng, frames=3):
    """Write a folder shaped like TrackingMovingObjects_PIV: parameters, PNGs, depth MATs."""
    k = np.array([[525.0, 0, 321.0], [0, 525.0, 241.0], [0, 0, 1]])   # MATLAB: 1-based
    cam = {'Kdepth': k, 'Krgb': k, 'R': np.eye(3), 'T': np.zeros((3, 1))}
    (root / 'images2').mkdir(parents=True)
    (root / 'cameraparametersAsus.mat').write_bytes(write_mat({'cam_params': cam}, True))
    colours, depths = [], []
    for n in range(1, frames + 1):
        rgb = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
        mm = rng.integers(500, 6000, (480, 640)).astype(np.uint16)
        mm[:10] = 0
        cv2.imwrite(str(root / 'images2' / f'rgb_image1_{n}.png'), rgb[..., ::-1])
        (root / 'images2' / f'depth1_{n}.mat').write_bytes(write_mat({'depth_array': mm}))
        colours.append(rgb)
        depths.append(mm)
    return colours, depths


def _piv_data(data, source, name='seq', frames=(2, 3)):
    folder = data / name
    folder.mkdir(parents=True)
    spec = {'source': 'piv', 'repository': 'someone/piv', 'commit': 'c' * 40, 'fps': 2.0,
            'folder': 'images2', 'camera': 1, 'frames': list(frames)}
    (folder / 'sequence.yaml').write_text(yaml.safe_dump(spec))
    D.write_groundtruth(folder / 'groundtruth.txt',
                        [(10.0, 20.0, 30.0, 40.0)] + [None] * (len(frames) - 1))
    write_source_sums(data, source, 'piv')
    return folder


def write_source_sums(data, source, name: str) -> None:
    """Write ``data``/sources.sha256 for every file under ``source``, as source ``name``."""
    sums = ''.join(f'{hashlib.sha256(p.read_bytes()).hexdigest()}  {name}/'
                   f'{p.relative_to(source).as_posix()}\n'
                   for p in sorted(source.rglob('*')) if p.is_file())
    (data / 'sources.sha256').write_text(sums)


@pytest.mark.parametrize('seed', SEEDS)
def test_convert_a_piv_folder_into_a_vot_rgbd_sequence(tmp_path, seed):
    rng = np.random.default_rng(seed)
    source = tmp_path / 'source'
    colours, depths = _piv_source(source, rng)
    folder = _piv_data(tmp_path / 'data', source)
    out = R.convert(folder, tmp_path / 'out', {'piv': source}, check_frames=False)
    seq = D.load_sequence(out)
    assert seq.layout == 'vot' and len(seq) == 2
    assert seq.groundtruth == [(10.0, 20.0, 30.0, 40.0), None]
    frames = list(seq.frames())
    # identity extrinsics and equal intrinsics: registration leaves every pixel where it is
    for frame, rgb, mm in zip(frames, colours[1:], depths[1:]):
        assert np.array_equal(frame.color, rgb)
        valid = mm > 0
        assert np.allclose(frame.depth[valid], mm[valid] * 0.001)
        assert np.isnan(frame.depth[~valid]).all()
    assert frames[0].intrinsics == D.Intrinsics(525.0, 525.0, 320.0, 240.0)   # 0-based
    assert [f.stamp for f in frames] == [0.0, 0.5]
    # the converted pixels' digests, committed, are checked on the next conversion
    (folder / 'frames.sha256').write_text((out / 'frames.sha256').read_text())
    assert R.convert(folder, tmp_path / 'again', {'piv': source}).is_dir()


def test_convert_refuses_a_changed_source_or_changed_frames(tmp_path):
    rng = np.random.default_rng(7)
    source = tmp_path / 'source'
    _piv_source(source, rng)
    folder = _piv_data(tmp_path / 'data', source)
    out = R.convert(folder, tmp_path / 'out', {'piv': source}, check_frames=False)
    sums = (out / 'frames.sha256').read_text()
    (folder / 'frames.sha256').write_text(sums.replace(sums[:4], '0000', 1))
    with pytest.raises(R.RealSetError, match='frame 1: converted pixels differ'):
        R.convert(folder, tmp_path / 'bad', {'piv': source})
    assert not (tmp_path / 'bad' / 'seq').exists()   # nothing half-written is left
    (source / 'images2' / 'depth1_3.mat').write_bytes(write_mat({'depth_array': np.zeros(
        (480, 640), np.uint16)}))
    with pytest.raises(R.RealSetError, match='depth1_3.mat: sha256 .* does not match'):
        R.convert(folder, tmp_path / 'bad', {'piv': source}, check_frames=False)


def test_a_bare_git_mirror_is_read_at_the_pinned_commit(tmp_path):
    import subprocess
    work = tmp_path / 'work'
    work.mkdir()
    (work / 'a.txt').write_text('first')

    def git(*args, cwd=work):
        return subprocess.run(['git', *args], cwd=cwd, check=True, capture_output=True,
                              text=True).stdout.strip()
    git('init', '-q')
    git('-c', 'user.name=t', '-c', 'user.email=t@t', 'add', 'a.txt')
    git('-c', 'user.name=t', '-c', 'user.email=t@t', 'commit', '-qm', 'one')
    first = git('rev-parse', 'HEAD')
    (work / 'a.txt').write_text('second')
    git('-c', 'user.name=t', '-c', 'user.email=t@t', 'commit', '-qam', 'two')
    git('clone', '-q', '--bare', str(work), str(tmp_path / 'mirror.git'), cwd=tmp_path)
    assert S.github_reader('x/y', first, tmp_path / 'mirror.git')('a.txt') == b'first'
    assert S.github_reader('x/y', first, work)('a.txt') == b'first'   # a checkout's .git
    with pytest.raises(R.RealSetError, match='cannot read'):
        S.github_reader('x/y', first, work)('missing.txt')


def test_main_reports_errors_without_a_traceback(capsys):
    assert R.main(['no_such_sequence']) == 2
    assert 'unknown real sequences' in capsys.readouterr().err


# ----------------------------------------------------------------------------- committed set

COMMITTED = R.sequence_folders()


def test_the_committed_set_is_there():
    assert len(COMMITTED) >= 6


@pytest.mark.parametrize('folder', COMMITTED, ids=lambda p: p.name)
def test_committed_ground_truth_is_the_interpolated_keyframes(folder):
    spec = R.load_spec(folder)
    gt = D.read_groundtruth(folder / 'groundtruth.txt')
    assert len(gt) == len(spec['frames']) and gt[0] is not None
    expected = L.interpolate(L.read_keyframes(folder / 'keyframes.txt'), len(gt))
    assert [None if b is None else tuple(round(v, 4) for v in b) for b in expected] == gt
    digests = S.read_checksums(folder / 'frames.sha256')
    assert sorted(digests) == [f'{i:08d}' for i in range(1, len(gt) + 1)]
    assert 'Labelled' in (folder / 'SOURCE.md').read_text()


def test_committed_sources_never_name_the_held_out_recordings():
    names = S.read_checksums(R.DATA / 'sources.sha256')
    assert not [n for n in names if n.startswith(('piv/images1/', 'piv/images4/'))]
    for folder in COMMITTED:
        assert R.load_spec(folder).get('folder') not in ('images1', 'images4')


def test_castel_converts_to_the_committed_frames(tmp_path):
    """The real SR300 frames (visp-images-data): the converter is deterministic end to end."""
    root = visp.visp_path('mbt-depth/castel').parents[1].parent
    out = R.convert(R.DATA / 'visp_castel_keep', tmp_path, {'visp': root})
    seq = D.load_sequence(out)
    assert len(seq) == 30
    frame = next(seq.frames())
    # registered SR300 depth: the keep (ground truth box) is nearer than the scene behind it
    x, y, w, h = (int(v) for v in seq.groundtruth[0])
    inside = np.nanmedian(frame.depth[y + h // 4:y + 3 * h // 4, x + w // 4:x + 3 * w // 4])
    assert 0.2 < inside < 1.0
    assert Path(out / 'intrinsics.txt').read_text().split()[0] == '615.167480'


def test_without_a_local_source_files_come_from_github_at_the_commit(tmp_path, monkeypatch):
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path))
    asked = []

    class Response:

        def __init__(self, url):
            asked.append(url)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def read(self):
            return b'frame bytes'
    monkeypatch.setattr(S.urllib.request, 'urlopen', lambda url, timeout: Response(url))
    read = S.github_reader('someone/piv', 'c' * 40, None)
    assert read('images2/depth1_1.mat') == b'frame bytes'
    assert read('images2/depth1_1.mat') == b'frame bytes'   # from the download cache
    assert asked == [f'https://raw.githubusercontent.com/someone/piv/{"c" * 40}/'
                     'images2/depth1_1.mat']

    def offline(url, timeout):
        raise OSError('network unreachable')
    monkeypatch.setattr(S.urllib.request, 'urlopen', offline)
    with pytest.raises(R.RealSetError, match='cannot download .*give a local clone'):
        read('images2/depth1_2.mat')


def test_real_sequences_convert_what_is_stale_and_list_what_is_missing(tmp_path, monkeypatch):
    calls = []

    def convert(folder, output, sources):
        calls.append(folder.name)
        if not folder.name.startswith('visp'):   # the GitHub sources (piv, bonn)
            raise R.RealSetError('cannot download (offline)')
        target = output / folder.name
        target.mkdir(parents=True)
        for name in ('groundtruth.txt', 'frames.sha256'):
            (target / name).write_bytes((folder / name).read_bytes())
        return target
    monkeypatch.setattr(R, 'convert', convert)
    paths, problems = R.real_sequences(tmp_path)
    visp_names = [f.name for f in COMMITTED if f.name.startswith('visp')]
    assert [p.name for p in paths] == visp_names
    assert len(problems) == len(COMMITTED) - len(visp_names)
    assert all('offline' in p for p in problems)
    calls.clear()
    R.real_sequences(tmp_path)   # current conversions are kept
    assert not [c for c in calls if c.startswith('visp')]
    (tmp_path / visp_names[0] / 'groundtruth.txt').write_text('1,2,3,4\n')   # stale
    R.real_sequences(tmp_path)
    assert visp_names[0] in calls
