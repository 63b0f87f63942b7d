"""``sqfilm movie RUN.h5 --out fall.mp4|fall.gif``: a movie of a real run that decodes, with one frame
per snapshot, each a real picture that changes as the object falls."""

import subprocess
import sys

import numpy as np
import pytest

iio = pytest.importorskip("imageio.v3")


def _decode(path, width=1280, height=640):
    """Every frame of a movie as floats in [0, 1], shape (frames, height, width, 3): GIF by Pillow
    (imageio), MP4 by imageio-ffmpeg's ffmpeg binary decoding to raw RGB (its Python readers leave
    pipes open, which this suite treats as an error)."""
    if path.suffix == ".gif":
        return np.asarray(iio.imread(path, index=None))[..., :3].astype(float) / 255.0
    import imageio_ffmpeg

    proc = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path), "-f", "rawvideo",
                           "-pix_fmt", "rgb24", "-"], capture_output=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == b"", proc.stderr
    size = width * height * 3
    assert len(proc.stdout) % size == 0
    return np.frombuffer(proc.stdout, dtype=np.uint8).reshape(-1, height, width, 3).astype(float) / 255.0


@pytest.mark.parametrize("suffix", ["mp4", "gif"])
def test_movie_has_one_decodable_frame_per_snapshot(small_fall, tmp_path, suffix):
    """The movie decodes (imageio: ffmpeg for MP4, Pillow for GIF) into exactly 9 frames of 1280 x
    640 pixels, one per snapshot (steps 0, 20, ..., 160), each a real picture (pixel std > 0.05 of
    full scale), and the first and last frames differ (the object has moved through the film)."""
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "movie", str(small_fall), "--out", f"fall.{suffix}"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"fall.{suffix}"
    frames = _decode(tmp_path / f"fall.{suffix}")
    assert frames.shape == (9, 640, 1280, 3)
    assert all(frame.std() > 0.05 for frame in frames)
    assert np.abs(frames[0] - frames[-1]).mean() > 0.01


def test_bad_movie_requests_are_one_line_exit_2(small_fall, tmp_path, assert_one_line_error):
    """An unknown suffix, a bad --fps, and a run without snapshots: exit 2, one line, no file."""
    import sqfilm
    from sqfilm.io.h5io import TrajectoryWriter

    def run(*args):
        return subprocess.run([sys.executable, "-m", "sqfilm", "movie", *args], capture_output=True, text=True,
                              cwd=tmp_path, timeout=120)

    assert_one_line_error(run(str(small_fall), "--out", "fall.avi"), ".mp4 or .gif")
    assert_one_line_error(run(str(small_fall), "--out", "fall.gif", "--fps", "0"), "fps")
    TrajectoryWriter(tmp_path / "bare.h5", sqfilm.Config()).close("stopped")
    assert_one_line_error(run("bare.h5", "--out", "bare.gif"), "no snapshots")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bare.h5"]


def test_an_existing_movie_is_refused_unless_force(small_fall, tmp_path, assert_one_line_error):
    """`sqfilm movie` onto an existing file: exit 2, one line, the file untouched; --force replaces it
    with a movie that decodes."""
    (tmp_path / "fall.gif").write_bytes(b"not a movie")
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "movie", str(small_fall), "--out", "fall.gif"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert_one_line_error(proc, "already exists (--force replaces it)")
    assert (tmp_path / "fall.gif").read_bytes() == b"not a movie"
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "movie", str(small_fall), "--out", "fall.gif", "--force"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert _decode(tmp_path / "fall.gif").shape[0] == 9
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fall.gif"]  # no temporary left behind
