"""Recorded animations of a run: every k-th tick drawn and streamed to a GIF or MP4.

The picture is the app's (:class:`swarm_abm.drawing.ArenaPainter`), with the
tick, the landmarks explored and the goodness so far on every frame. One figure
is reused for the whole run and each frame is written to the file as soon as it
is drawn, so memory does not grow with the number of frames:

* **GIF** through Pillow: every frame mapped to one palette and appended to the
  open file (:class:`GifWriter`), not Pillow's ``save_all``, which keeps every
  frame until the end;
* **MP4** (H.264) through the ``ffmpeg`` binary that ``imageio-ffmpeg`` ships
  (the ``video`` extra), fed one raw frame at a time.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np

from swarm_abm.drawing import arena_figure
from swarm_abm.errors import SwarmConfigError
from swarm_abm.outputs import check_output_file

FORMATS = (".gif", ".mp4")
TRANSPARENT = 255  # GIF palette index of "unchanged since the previous frame"
VIDEO_HINT = 'pip install "swarm-abm[video]" (installs imageio-ffmpeg, which ships ffmpeg)'


def check_out(out: Path) -> None:
    """Raise a :class:`SwarmConfigError` if ``out`` cannot take an animation."""
    suffix = check_output_file(out, FORMATS, "animation")
    if suffix == ".mp4":
        _ffmpeg_writer()  # fails early, before any simulation, when the extra is missing
    existed = out.exists()
    try:
        open(out, "ab").close()
        if not existed:
            out.unlink()
    except OSError as err:
        raise SwarmConfigError(f"cannot write the output file ({err.strerror or err})",
                               key="--out", value=str(out),
                               allowed="a writable file path") from None  # fmt: skip


class GifWriter:
    """Appends RGB frames to a looping GIF as they come (constant memory).

    The first frame, with a swatch of ``colours`` (the colours the picture can
    show, so that states absent from the first frame still get exact entries),
    fixes one 256-colour palette; every frame is mapped to it (no dithering)
    and appended to the open file with Pillow's GIF frame encoder.

    Args:
        path: the file to write.
        fps: frames per second (GIF stores delays in 1/100 s).
        colours: RGB(A) colours in [0, 1] to reserve palette entries for.

    """

    def __init__(self, path: Path, fps: float, colours=()) -> None:
        self.path = Path(path)
        self.delay_ms = max(20, int(round(1000 / fps / 10)) * 10)
        self.colours = [tuple(c)[:3] for c in colours]
        self._fp = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        self._palette = None
        self._previous: np.ndarray | None = None  # the last frame's palette indices
        self.frames = 0

    def _make_palette(self, image):
        from PIL import Image

        width = image.size[0]
        swatch = np.zeros((40, width, 3), dtype=np.uint8)
        if self.colours:
            cells = np.array_split(np.arange(width), len(self.colours))
            for cols, colour in zip(cells, self.colours, strict=True):
                swatch[:, cols] = np.round(np.asarray(colour) * 255).astype(np.uint8)
        both = np.concatenate([np.asarray(image), swatch])
        # 255 colours: index 255 is kept for "same as the previous frame" (transparent)
        quantized = Image.fromarray(both, "RGB").quantize(
            255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
        table = quantized.getpalette("RGB")[: 3 * 255]
        table += table[:3] * (255 - len(table) // 3)  # pad with repeats of entry 0
        palette = Image.new("P", (1, 1))
        palette.putpalette(table + [255, 0, 255])
        return palette

    def write(self, rgb: np.ndarray) -> None:
        """Append one ``(height, width, 3)`` uint8 frame."""
        from PIL import GifImagePlugin, Image

        image = Image.fromarray(np.ascontiguousarray(rgb), "RGB")
        if self._palette is None:
            self._palette = self._make_palette(image)
            table = bytes(self._palette.getpalette("RGB")[: 3 * 256]).ljust(768, b"\0")
            # logical screen with a 256-colour global table, then the NETSCAPE
            # application extension: loop forever
            screen = b"GIF89a" + struct.pack("<HHBBB", *image.size, 0xF7, 0, 0)
            loop = b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00"
            self._fp.write(screen + table + loop)
        frame = image.quantize(palette=self._palette, dither=Image.Dither.NONE)
        pixels = np.asarray(frame)
        if self._previous is not None:
            # pixels unchanged since the previous frame become transparent: long runs of
            # one index, which LZW packs into a few bytes (most of the arena is still)
            changed = np.where(pixels == self._previous, TRANSPARENT, pixels)
            frame = Image.fromarray(changed.astype(np.uint8), "P")
            frame.putpalette(self._palette.getpalette("RGB"))
        self._previous = pixels
        for chunk in GifImagePlugin.getdata(frame, duration=self.delay_ms,
                                            transparency=TRANSPARENT, disposal=1):  # fmt: skip
            self._fp.write(chunk)
        self.frames += 1

    def close(self) -> None:
        """Write the trailer and close the file."""
        if not self._fp.closed:
            self._fp.write(b";")
            self._fp.close()


def _ffmpeg_writer():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise SwarmConfigError(
            "MP4 output needs imageio-ffmpeg, which is not installed",
            key="--out",
            allowed=f"a .gif file, or {VIDEO_HINT}",
        ) from None
    return imageio_ffmpeg


class Mp4Writer:
    """Streams RGB frames to ffmpeg (H.264, yuv420p) as they come."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = Path(path)
        self.fps = fps
        self._gen = None
        self.frames = 0

    def write(self, rgb: np.ndarray) -> None:
        """Append one ``(height, width, 3)`` uint8 frame (both sides multiples of 16)."""
        if self._gen is None:
            height, width = rgb.shape[:2]
            self._gen = _ffmpeg_writer().write_frames(
                str(self.path), (width, height), fps=self.fps, codec="libx264",
                pix_fmt_in="rgb24", pix_fmt_out="yuv420p", quality=7, macro_block_size=16,
                ffmpeg_log_level="error",
            )  # fmt: skip
            self._gen.send(None)
        self._gen.send(np.ascontiguousarray(rgb))
        self.frames += 1

    def close(self) -> None:
        """Finish the video."""
        if self._gen is not None:
            self._gen.close()
            self._gen = None


def open_writer(out: Path, fps: float, colours=()):
    """The streaming writer for ``out``'s suffix (``.gif`` or ``.mp4``)."""
    if out.suffix.lower() == ".mp4":
        return Mp4Writer(out, fps)
    return GifWriter(out, fps, colours)


def frame_ticks(ticks: int, every: int) -> list[int]:
    """The ticks that become frames: k, 2k, ... and the last tick, ``ticks``."""
    shown = list(range(every, ticks + 1, every))
    if not shown or shown[-1] != ticks:
        shown.append(ticks)
    return shown


def n_frames(ticks: int, every: int) -> int:
    """How many frames :func:`animate` writes for a run of ``ticks`` ticks."""
    return len(frame_ticks(ticks, every))


def animate(
    model,
    out: Path,
    *,
    every: int = 10,
    fps: float = 20.0,
    height_px: int = 480,
    ranges: bool = False,
    progress: Callable[[int], None] | None = None,
) -> int:
    """Run ``model`` to its horizon, writing every ``every``-th tick to ``out``.

    Frames show ticks k, 2k, ... and the last tick (:func:`frame_ticks`). ``progress`` is called
    with the tick after every step. Returns the number of frames written. The
    file is complete even when the run is interrupted (Ctrl-C): the frames so
    far are kept and the exception propagates.
    """
    if every < 1:
        raise SwarmConfigError("invalid frame interval", key="--every", value=every,
                               allowed="a whole number >= 1")  # fmt: skip
    out = Path(out)
    fig, painter = arena_figure(model, height_px=height_px, ranges=ranges)
    writer = open_writer(out, fps, painter.colours())
    try:
        while model.running:
            model.step()
            if progress is not None:
                progress(model.steps)
            if model.steps % every == 0 or not model.running:
                writer.write(painter.render()[:, :, :3])
    finally:
        writer.close()
        fig.clear()
    return writer.frames
