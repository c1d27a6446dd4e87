"""Plots written next to the results (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from nanorheo.io.files import atomic_write_bytes


def save_figure(fig, path: str | Path) -> None:
    """Save a matplotlib figure atomically (format from the suffix)."""
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png")
    atomic_write_bytes(path, buf.getvalue())


def profile_plot(path: str | Path, z: np.ndarray, v: np.ndarray, err: np.ndarray,
                 title: str, fit_lines: list[tuple[np.ndarray, np.ndarray]] = ()) -> None:
    """Velocity profile v(z) with error bars and the fitted branches, saved as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    ax.errorbar(z, v, yerr=err, fmt="o", ms=4, capsize=2, label="measured")
    for k, (zz, vv) in enumerate(fit_lines):
        ax.plot(zz, vv, "-", color="C1", label="linear fit" if k == 0 else None)
    ax.set_xlabel("z [a0]")
    ax.set_ylabel(r"$\langle v_x \rangle$ [a0/$\tau$]")
    ax.set_title(title, fontsize=9)
    ax.legend(frameon=False)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def series_plot(path: str | Path, x: np.ndarray, y: np.ndarray, err: np.ndarray, xlabel: str,
                ylabel: str, curves: dict[str, tuple[np.ndarray, np.ndarray]],
                log_y: bool = False, log_x: bool = False) -> None:
    """Measured points with error bars and named reference curves, saved as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    ax.errorbar(x, y, yerr=err, fmt="o", ms=5, capsize=3, color="k", label="nanorheo")
    for k, (label, (xx, yy)) in enumerate(curves.items()):
        ax.plot(xx, yy, "-", color=f"C{k}", label=label)
    if log_y:
        ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def convergence_plot(path: str | Path, h: np.ndarray, error: np.ndarray, order: float,
                     title: str) -> None:
    """Relative error versus mesh size on log-log axes with a fitted-order guide line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    ax.loglog(h, error, "o-", color="k", label="nanorheo")
    if np.isfinite(order) and error[-1] > 0:
        guide = error[-1] * (h / h[-1]) ** 2
        ax.loglog(h, guide, "--", color="C0", label="slope 2")
        ax.set_title(f"{title}; observed order {order:.2f}", fontsize=9)
    ax.set_xlabel("mesh size h")
    ax.set_ylabel("relative error of K")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def rdf_plot(path: str | Path, curves: dict, column: str, title: str,
             implicit: bool = True) -> None:
    """g(r) curves per volume fraction (``curves[phi] = (explicit table, implicit table)``,
    each a dict with ``r`` and ``column``): explicit black, implicit red (the report's Fig. 11
    colours), one line style per phi."""
    plt = _pyplot()
    styles = ("-.", "--", "-", ":")
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for k, (phi, (ex, im)) in enumerate(sorted(curves.items())):
        style = styles[k % len(styles)]
        ax.plot(ex["r"], ex[column], style, color="k", label=f"explicit, phi {phi:.3f}")
        if implicit:
            ax.plot(im["r"], im[column], style, color="C3", label=f"implicit, phi {phi:.3f}")
    ax.set_xlabel(r"r [$\sigma$]")
    ax.set_ylabel(column)
    ax.set_title(title, fontsize=9)
    ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def diffusion_plot(path: str | Path, rows: list[dict], fits: dict) -> None:
    """D/D0 against phi_v per Hamaker pair with error bars, the fitted lines and Cichocki &
    Felderhof's 1 - 2.1 phi (the report's Fig. 12)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    pairs = sorted({r["pair"] for r in rows})
    grid = np.linspace(0.0, max(r["phi"] for r in rows) * 1.05, 50)
    for k, name in enumerate(pairs):
        sel = [r for r in rows if r["pair"] == name]
        ax.errorbar([r["phi"] for r in sel], [r["D_over_D0"] for r in sel],
                    yerr=[r["D_over_D0_err"] for r in sel], fmt="os"[k % 2], ms=5, capsize=3,
                    color=f"C{k}", label=f"A_nn {sel[0]['A_nn']:.3g}, A_ns {sel[0]['A_ns']:.3g}")
        if name in fits:
            f = fits[name]
            ax.plot(grid, f["intercept"] + f["slope"] * grid, "-", color=f"C{k}", lw=0.8)
    ax.plot(grid, 1.0 - 2.1 * grid, "--", color="k", label="1 - 2.1 phi (Cichocki–Felderhof)")
    ax.set_xlabel(r"$\phi_v$")
    ax.set_ylabel(r"$D / D_0$")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
