"""``servo --video``'s caption is legible under every OpenCV (issue 14): one text on a dark box,
not a shadow drawn thicker whose glyphs OpenCV 5 spaces wider than the text's."""

from __future__ import annotations

import cv2
import numpy as np

from ravs_joint.perception.obb import OBB
from ravs_joint.sim.video import CAPTION_FONT, CAPTION_SCALE, ServoVideo, draw_caption

BACKGROUND = (200, 120, 60)   # BGR: no grey, so what the caption changed is told apart from the box's greys


def test_the_caption_lies_on_its_box_and_the_box_holds_the_text():
    img = np.zeros((60, 640, 3), np.uint8)
    img[:] = BACKGROUND
    text = "t  1.234 s   true error    3.21 px  +1.00 deg   no detection"
    x0, y0, x1, y1 = draw_caption(img, text, (10, 22))
    (w, h), baseline = cv2.getTextSize(text, CAPTION_FONT, CAPTION_SCALE, 1)
    assert x0 <= 10 and y0 <= 22 - h and x1 >= 10 + w and y1 >= 22 + baseline, "the box covers the text's extent"
    changed = np.any(img != BACKGROUND, axis=2)
    inside = np.zeros_like(changed)
    inside[y0:y1 + 1, x0:x1 + 1] = True
    assert not np.any(changed & ~inside), "nothing is drawn outside the box (no shadow off the text)"
    box = img[y0:y1 + 1, x0:x1 + 1].astype(int)
    assert np.all(box[..., 0] == box[..., 1]) and np.all(box[..., 1] == box[..., 2]), \
        "inside the box only the box's grey and the white text blended over it"
    assert np.max(box) >= 230 and np.min(box) <= 40, "white text on a dark box"
    white = box[..., 0] >= 128
    assert white.sum() > 5 * len(text.replace(" ", "")), "the text is drawn"


def test_the_video_frames_caption_is_on_its_box():
    video = ServoVideo("unused.mp4", 30.0, np.array([320.0, 240.0]), 0.0)
    image = np.zeros((480, 640, 3), np.uint8)
    image[:] = BACKGROUND
    img = video.draw(1.234, image, None, OBB(300.0, 250.0, 80.0, 40.0, 0.1, 1.0))
    top = img[:40]
    changed = np.any(top != BACKGROUND, axis=2)
    rows, cols = np.nonzero(changed)
    y0, y1, x0, x1 = rows.min(), rows.max(), cols.min(), cols.max()
    box = top[y0:y1 + 1, x0:x1 + 1].astype(int)
    assert np.all(box[..., 0] == box[..., 2]), "the caption's region is greys only: box and text, nothing garbled"
    assert video.frames == 0, "drawing writes nothing"
