"""Compiled sampling kernels of the distribution families."""

from __future__ import annotations

from numba import njit

__all__ = ["normal_fill_kernel"]


@njit(nogil=True, cache=True)
def normal_fill_kernel(gen, out, mean, sigma):  # pragma: no cover - compiled
    """out[i] = mean + sigma z_i for the next out.size standard normals z of the numpy Generator
    ``gen``: numba's port of numpy's ziggurat, the same stream as ``gen.standard_normal`` (about 2.5x
    faster than numpy's own fill, whose bit generator is called through a pointer per draw)."""
    for i in range(out.shape[0]):
        out[i] = mean + sigma * gen.standard_normal()
