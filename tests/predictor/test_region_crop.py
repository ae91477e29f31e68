"""The square crop of Section VI.E (side = long edge, centred, padded) and its inverse map."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from predictor.errors import InvalidBoxError
from predictor.region import CropBox, box_centre, crop_image, region_centre, square_crop


def test_square_side_is_the_long_edge_centred_on_the_box():
    crop = square_crop((100.0, 200.0, 180.0, 240.0), (640, 480))
    assert (crop.width, crop.height) == (80, 80)
    # Box centre (140, 220); crop pixels 100..179 × 180..259, centre (139.5, 219.5).
    assert (crop.x0, crop.y0) == (100, 180)
    tall = square_crop((10.0, 10.0, 30.0, 70.0))
    assert (tall.x0, tall.y0, tall.width, tall.height) == (-10, 10, 60, 60)


def test_padded_not_clipped_at_the_border():
    image = np.arange(6 * 8 * 3, dtype=np.uint8).reshape(6, 8, 3) + 1
    crop = square_crop((-1.0, 1.0, 3.0, 3.0), (8, 6))  # side 4, reaches past the left edge
    assert (crop.x0, crop.y0, crop.width) == (-1, 0, 4)
    out = crop_image(image, crop)
    assert out.shape == (4, 4, 3) and out.dtype == np.uint8
    assert (out[:, 0] == 0).all()  # the column left of the image is padding
    np.testing.assert_array_equal(out[:, 1:], image[0:4, 0:3])
    grey = crop_image(image[..., 0], CropBox(6, 4, 4, 4), fill=255)
    np.testing.assert_array_equal(grey[:2, :2], image[4:6, 6:8, 0])
    assert (grey[2:, :] == 255).all() and (grey[:, 2:] == 255).all()


def test_map_back_from_a_smaller_heatmap():
    crop = CropBox(100, 50, 224, 224)
    # A 56×56 heatmap: each cell covers 4×4 crop pixels; cell (0, 0) centre = crop (1.5, 1.5).
    np.testing.assert_allclose(crop.to_image([0.0, 0.0], (56, 56)), [101.5, 51.5])
    np.testing.assert_allclose(crop.to_image([[55.0, 55.0]], (56, 56)), [[321.5, 271.5]])
    np.testing.assert_allclose(crop.to_image([10.0, 20.0]), [110.0, 70.0])  # crop at full size
    pts = np.array([[3.25, 7.5], [40.0, 0.0]])
    np.testing.assert_allclose(crop.to_map(crop.to_image(pts, (56, 56)), (56, 56)), pts)
    # Non-square heatmaps scale each axis on its own.
    np.testing.assert_allclose(CropBox(0, 0, 640, 480).to_image([0.0, 0.0], (60, 80)), [3.5, 3.5])


def test_map_agrees_with_cv2_resize():
    """A bright pixel in the image is found back at its place through crop, resize and map."""
    image = np.zeros((480, 640), dtype=np.float32)
    image[300:304, 212:216] = 1.0  # centre (213.5, 301.5)
    crop = square_crop((150.0, 250.0, 290.0, 340.0), (640, 480))
    heatmap = cv2.resize(crop_image(image, crop), (35, 35), interpolation=cv2.INTER_AREA)
    found = crop.to_image(region_centre(heatmap), heatmap.shape)
    scale = crop.width / 35
    assert np.abs(found - [213.5, 301.5]).max() <= scale / 2 + 1e-9


def test_crop_box_json_and_prediction_convention():
    crop = square_crop((100.0, 200.0, 180.0, 240.0))
    assert CropBox.from_json(crop.to_json()) == crop
    # The Prediction's crop_box (x1, y1, x2, y2) with x2 = x0 + width.
    assert CropBox.from_json([100, 180, 180, 260]) == crop
    assert crop.xyxy == (100, 180, 180, 260)


@pytest.mark.parametrize(
    "box,match",
    [
        ((10, 10, 5, 20), "empty or inverted"),
        ((10, 10, 20), r"\(x1, y1, x2, y2\)"),
        ((np.nan, 0, 1, 1), r"\(x1, y1, x2, y2\)"),
        ((700, 10, 720, 20), "outside the 640×480"),
    ],
)
def test_bad_boxes(box, match):
    with pytest.raises(InvalidBoxError, match=match):
        square_crop(box, (640, 480))


def test_bad_crop_boxes():
    with pytest.raises(InvalidBoxError, match="empty"):
        CropBox(0, 0, 0, 10)
    with pytest.raises(InvalidBoxError, match="finite"):
        CropBox(0, float("inf"), 1, 1)


def test_box_centre_is_in_pixel_centre_coordinates():
    # A box covering pixels 10..19 × 4..5 (edge coordinates 10–20, 4–6).
    np.testing.assert_array_equal(box_centre((10, 4, 20, 6)), [14.5, 4.5])
    with pytest.raises(InvalidBoxError, match="empty or inverted"):
        box_centre((3, 3, 3, 4))


def test_crop_far_larger_than_the_image_is_refused():
    # before: np.full of the padded crop (here 3 TB: MemoryError; 1e5 px: 30 GB filled)
    img = np.zeros((64, 64, 3), np.uint8)
    with pytest.raises(InvalidBoxError, match="more than twice the 64×64 image"):
        crop_image(img, CropBox(0, 0, 1e6, 1e6))
    assert crop_image(img, CropBox(-32, -32, 128, 128)).shape == (128, 128, 3)
