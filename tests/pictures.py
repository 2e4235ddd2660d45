"""Pixel statistics of the PNG pictures the reports write (a picture is checked by what
it shows, not by its file size)."""

import numpy as np
from matplotlib import colormaps
from matplotlib import image as mpimg
from scipy.spatial import cKDTree


def _rgb(path):
    img = mpimg.imread(path)
    return img[..., :3].reshape(-1, 3).astype(float)


def coloured_fraction(path, min_saturation=0.3):
    """Fraction of pixels with a saturated colour (data lines, filled maps; not the
    white background, the black axes and text or grey grids)."""
    rgb = _rgb(path)
    hi, lo = rgb.max(-1), rgb.min(-1)
    sat = np.where(hi > 0, (hi - lo) / np.maximum(hi, 1e-9), 0.0)
    return float(np.mean(sat >= min_saturation))


def colormap_fraction(path, name="viridis", tol=0.03):
    """Fraction of pixels within tol (RGB distance) of the colormap's colours."""
    rgb = _rgb(path)
    cmap = colormaps[name](np.linspace(0.0, 1.0, 256))[:, :3]
    # A k-d tree over the 256 colours: the brute-force pixel x colour distance table
    # took a minute on the workspace report's maps.
    dist, _ = cKDTree(cmap).query(rgb, distance_upper_bound=tol)
    return float(np.mean(dist <= tol))
