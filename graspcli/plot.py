"""Pictures of result files (``graspcli plot``); matplotlib is the optional extra ``[plot]``.

Each figure is drawn from a stored result tree (and, for the grasp drawing, the spec text the
result carries), so a plot can be made long after the analysis:

- a planar grasp (``/sliding`` or ``/rolling``): object frame, finger links and joints,
  contact frames with their curvature circles, contact forces, and the translational grasp
  stiffness as an ellipse with the unstable eigen-directions marked;
- a sweep: the stability margin along one axis with the boundary, or the stable/unstable map
  over two axes with the located boundary points;
- any analyzer with complex eigenvalues (contact dynamics, modal): the eigenvalues in the
  complex plane with the left half-plane shaded, and a stored free response q(t);
- gravity-spring: the stable cone of centre-of-gravity directions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspcli.errors import SpecError
from graspcli.io.atomic import replacing
from graspcli.results import Array, Group, units_text

FORMATS = (".png", ".svg", ".pdf")


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SpecError("plotting needs matplotlib: pip install 'graspcli[plot]'") from None
    return plt


def available_plots(root: Group) -> list[str]:
    """The plots this result supports, by name."""
    names = []
    if root.attrs.get("kind") == "sweep":
        return [f"sweep-{n}" for n, g in root["sweep"].children.items() if n != "axes" and isinstance(g, Group)]
    for name in ("sliding", "rolling"):
        if name in root.children:
            names.append(f"grasp-{name}")
    for name, g in root.children.items():
        if not isinstance(g, Group) or name in ("spec", "provenance", "sliding", "rolling"):
            continue
        if any(isinstance(n, Array) and p.endswith("eigenvalues") and np.iscomplexobj(n.data) for p, n in g.walk()):
            names.append(f"eigenvalues-{name}")
        if "response/q" in g and "response/t" in g:
            names.append(f"response-{name}")
        if "sweep/min_eigenvalue" in g and "sweep/beta_g" in g:
            names.append(f"cone-{name}")
    return names


def make_figure(root: Group, which: str | None = None):
    """The matplotlib Figure of plot ``which`` (default: the first available)."""
    names = available_plots(root)
    if not names:
        raise SpecError("this result has nothing to plot")
    which = which or names[0]
    if which not in names:
        raise SpecError(f"no plot {which!r} for this result (available: {', '.join(names)})")
    kind, _, target = which.partition("-")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 6.0), dpi=110)
    if kind == "sweep":
        _draw_sweep(fig, ax, root["sweep"], target)
    elif kind == "grasp":
        _draw_grasp(ax, root, target)
    elif kind == "eigenvalues":
        _draw_complex_eigenvalues(ax, root[target], target)
    elif kind == "response":
        _draw_response(ax, root[target], target)
    elif kind == "cone":
        _draw_cone(ax, root[target], target)
    fig.tight_layout()
    return fig


def check_figure_path(path: Path) -> None:
    """The figure type is known from the suffix (checked before anything is drawn)."""
    if path.suffix.lower() not in FORMATS:
        raise SpecError(f"unsupported figure type {path.suffix.lower()!r} (use {', '.join(FORMATS)})", file=str(path))


def save_figure(fig, path: Path) -> None:
    """Write the figure atomically (temporary file in the same folder, then rename)."""
    check_figure_path(path)
    suffix = path.suffix.lower()
    with replacing(path, suffix=suffix) as tmp:
        fig.savefig(tmp, format=suffix[1:])


# --- the planar grasp ------------------------------------------------------------------------

def _draw_grasp(ax, root: Group, contact: str) -> None:
    from graspcli import kinematics as kin
    from graspcli.spec import load_spec

    spec = load_spec("<stored spec>", text=str(root["spec/text"].data[()]))
    grasp = spec.planar
    A_o = grasp.object_pose
    result = root[contact]
    scale = _grasp_scale(grasp)
    for finger in grasp.fingers:
        frames = kin.chain_frames(finger.base, [j.fixed for j in finger.joints])
        tip = frames[-1] @ finger.tip
        pts = np.vstack([finger.base[:2, 2], frames[:, :2, 2], tip[:2, 2]])
        ax.plot(pts[:, 0], pts[:, 1], "-", color="0.35", lw=2.5, solid_capstyle="round", zorder=2)
        for frame, joint in zip(frames, finger.joints):
            marker = "s" if joint.kind == "prismatic" else "o"
            ax.plot(*frame[:2, 2], marker, ms=6, mfc="white", mec="0.2", zorder=3)
        ax.plot(*finger.base[:2, 2], "^", ms=9, color="0.2", zorder=3)
        c = finger.contact
        Lo = A_o @ c.object_frame
        p, n = Lo[:2, 2], Lo[:2, 0]
        for kappa, sign, colour in ((c.kappa_object, -1, "tab:blue"), (c.kappa_finger, +1, "tab:orange")):
            if abs(kappa) > 1e-12:
                centre = p + sign * n / kappa
                ax.add_patch(_circle(centre, abs(1 / kappa), colour))
        ax.annotate("", p + 0.8 * scale * n, p, arrowprops=dict(arrowstyle="-|>", color="tab:blue", lw=1))
        force = -n * c.normal_force + Lo[:2, 1] * (-c.tangential_force)
        f_len = 1.5 * scale * force / max(1e-12, max(f.contact.normal_force for f in grasp.fingers))
        ax.annotate("", p, p - f_len, arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=2))
        out = -f_len / max(np.linalg.norm(f_len), 1e-300)
        ax.text(*(p - f_len + 0.4 * scale * out), f"{finger.name}\n{c.normal_force:g} N", color="tab:red",
                fontsize=8, ha="center", va="center")
    ax.plot(*A_o[:2, 2], "+", ms=12, mew=2, color="k", zorder=4)
    _draw_stiffness(ax, result, A_o, scale)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    verdict = result.attrs.get("verdict", "")
    reason = str(result.attrs.get("reason", ""))
    ax.set_title(f"{root.attrs.get('name', '')}: {contact} contact — {verdict}\n"
                 + (f"{_wrap(reason.partition(': ')[2])}\n" if reason else "") +
                 "blue: object surface & normal, orange: fingertip, red: contact forces", fontsize=10)
    ax.grid(True, alpha=0.3)


def _grasp_scale(grasp) -> float:
    pts = [grasp.object_pose[:2, 2]] + [f.base[:2, 2] for f in grasp.fingers]
    span = np.ptp(np.array(pts), axis=0).max()
    return 0.08 * span if span > 0 else 0.01


def _circle(centre, radius, colour):
    from matplotlib.patches import Circle

    return Circle(centre, radius, fill=False, ls="--", lw=0.8, color=colour, alpha=0.7)


def _draw_stiffness(ax, result: Group, A_o: np.ndarray, scale: float) -> None:
    """Translational stiffness H[:2, :2] as an ellipse (axes ∝ |λ|, base frame), unstable
    eigen-directions of the full H as dashed red arrows."""
    from matplotlib.patches import Ellipse

    H = np.asarray(result["grasp/stiffness"].data)
    R = A_o[:2, :2]
    Ht = R @ H[:2, :2] @ R.T
    lam, V = np.linalg.eigh(Ht)
    size = 3 * scale * np.abs(lam) / max(np.abs(lam).max(), 1e-300)
    angle = np.degrees(np.arctan2(V[1, 1], V[0, 1]))
    stable_t = np.all(lam > -float(result["grasp"].attrs.get("eigen_tolerance", 0.0)))
    ax.add_patch(Ellipse(A_o[:2, 2], 2 * size[1], 2 * size[0], angle=angle, fill=False,
                         color="tab:green" if stable_t else "tab:purple", lw=1.5,
                         label="translational stiffness (axes ∝ |λ| of H_xy)"))
    full_lam = np.asarray(result["grasp/eigenvalues"].data)
    full_V = np.asarray(result["grasp/eigenvectors"].data)
    # the analyzer's own zero band: an eigenvalue within it is zero, not unstable
    tol = float(result["grasp"].attrs.get("eigen_tolerance", 0.0))
    notes = []
    for k, value in enumerate(full_lam):
        if value >= -tol:
            continue
        rotational = abs(full_V[2, k]) > np.linalg.norm(full_V[:2, k])
        notes.append(f"unstable λ{k + 1} = {value:.3g} ({'mostly rotation ζ' if rotational else 'translation'})")
        if not rotational:
            d = R @ full_V[:2, k]
            tip = A_o[:2, 2] + 3 * scale * d / np.linalg.norm(d)
            ax.annotate("", tip, A_o[:2, 2], arrowprops=dict(arrowstyle="-|>", ls="--", color="red", lw=1.5))
            ax.annotate("", 2 * A_o[:2, 2] - tip, A_o[:2, 2],
                        arrowprops=dict(arrowstyle="-|>", ls="--", color="red", lw=1.5))
    if notes:
        ax.text(0.02, 0.98, "\n".join(notes), transform=ax.transAxes, va="top", ha="left", fontsize=8,
                color="red", bbox=dict(facecolor="white", edgecolor="red", alpha=0.85))
    ax.legend(loc="lower right", fontsize=8)


# --- sweeps ------------------------------------------------------------------------------------

def _draw_sweep(fig, ax, sweep: Group, name: str) -> None:
    """1 axis: each analyzer's margin along it, invalid/failed points marked on the zero line;
    2 axes: the map of stable / not stable / invalid points. Both over the sweep's own range."""
    axes = [sweep["axes"][k] for k in sweep["axes"].children]
    analyzers = [name] + [n for n, g in sweep.children.items() if n not in ("axes", name) and isinstance(g, Group)]
    g = sweep[name]
    if len(axes) == 1:
        x = np.asarray(axes[0].data)
        ax.plot(x, g["margin"].data, "o-", ms=3, label=f"{name}: {g['margin'].description}")
        for other in analyzers[1:]:
            ax.plot(x, sweep[other]["margin"].data, "s-", ms=3, label=f"{other}")
        bad = _invalid(g).ravel()
        if np.any(bad):
            ax.plot(x[bad], np.zeros(int(bad.sum())), "x", color="0.4", ms=7, mew=1.5,
                    label=f"{name}: invalid or failed ({int(bad.sum())} points)")
        ax.axhline(0, color="k", lw=0.8)
        for n in analyzers:
            if "boundary/axis_0" in sweep[n]:
                for b in sweep[n]["boundary/axis_0"].data[:, 0]:
                    ax.axvline(b, ls="--", color="tab:red", lw=1)
        ax.set_xlim(*_span(x))
        ax.set_xlabel(f"{axes[0].description.split(' (')[0]} ({units_text(axes[0].units)})")
        ax.set_ylabel(f"margin ({units_text(g['margin'].units)})")
        ax.legend(fontsize=8)
        ax.set_title(f"{name}: stability margin along the sweep; dashed: located boundary\n{_counts(g)}", fontsize=10)
    else:
        x, y = np.asarray(axes[0].data), np.asarray(axes[1].data)
        stable = np.asarray(g["stable"].data)
        bad = _invalid(g)
        while stable.ndim > 2:
            stable, bad = stable[..., 0], bad[..., 0]
        from matplotlib.colors import ListedColormap

        state = np.where(bad, 2.0, stable.astype(float))  # 0 not stable, 1 stable, 2 invalid/failed
        ax.pcolormesh(x, y, state.T, cmap=ListedColormap(["#f4a6a6", "#a8e0a8", "#c8c8c8"]),
                      shading="nearest", vmin=0, vmax=2)
        for k in (0, 1):
            path = f"boundary/axis_{k}"
            if path in g and len(g[path].data):
                pts = np.asarray(g[path].data)
                ax.plot(pts[:, 0], pts[:, 1], ".", color="k", ms=3, label="boundary" if k == 0 else None)
        ax.set_xlim(*_span(x))
        ax.set_ylim(*_span(y))
        ax.set_xlabel(f"{axes[0].description.split(' (')[0]} ({units_text(axes[0].units)})")
        ax.set_ylabel(f"{axes[1].description.split(' (')[0]} ({units_text(axes[1].units)})")
        ax.set_title(f"{name}: stable (green) / not stable (red) / invalid or failed (grey)\n{_counts(g)}",
                     fontsize=10)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")


def _invalid(g: Group) -> np.ndarray:
    """Points whose input was rejected or whose evaluation failed (bool, grid shape)."""
    verdict = np.asarray(g["verdict"].data).astype(str)
    return (verdict == "invalid") | (verdict == "failed")


def _span(values: np.ndarray) -> tuple[float, float]:
    """The axis range of the grid itself, padded by half a step (a single value gets ±1 %)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.5 * (hi - lo) / max(len(values) - 1, 1) if hi > lo else max(abs(lo) * 0.01, 1e-12)
    return lo - pad, hi + pad


def _counts(g: Group) -> str:
    kinds = ("stable", "unstable", "marginal", "invalid", "failed")
    if all(f"n_{k}" in g.attrs for k in kinds):
        return ", ".join(f"{int(g.attrs[f'n_{k}'])} {k}" for k in kinds)
    return f"{100 * float(g.attrs.get('stable_fraction', 0)):.1f} % stable"


def _wrap(text: str, width: int = 90) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


# --- dynamics --------------------------------------------------------------------------------

def _draw_complex_eigenvalues(ax, group: Group, name: str) -> None:
    lam = None
    for p, n in group.walk():
        if isinstance(n, Array) and p.endswith("eigenvalues") and np.iscomplexobj(n.data):
            lam, units = np.asarray(n.data).ravel(), units_text(n.units)
            break
    # the spectrum that decides (structural zeros removed), when the analyzer stores one
    kept = group.children.get("remaining_eigenvalues")
    if isinstance(kept, Array) and kept.data.size:
        ax.plot(lam.real, lam.imag, "o", ms=10, mfc="none", color="0.5", label="all eigenvalues of A")
        lam = np.asarray(kept.data).ravel()
    span = max(np.abs(lam.real).max(), np.abs(lam.imag).max(), 1e-12) * 1.2
    ax.axvspan(-span, 0, color="#a8e0a8", alpha=0.4, label="left half-plane (stable)")
    ax.axhline(0, color="k", lw=0.6)
    ax.axvline(0, color="k", lw=0.6)
    ax.plot(lam.real, lam.imag, "x", ms=9, mew=2, color="tab:blue",
            label="deciding eigenvalues" if isinstance(kept, Array) else "eigenvalues")
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.set_xlabel(f"Re λ ({units})")
    ax.set_ylabel(f"Im λ ({units})")
    ax.set_title(f"{name}: eigenvalues — {group.attrs.get('verdict', '')}", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)


def _draw_response(ax, group: Group, name: str) -> None:
    """The stored free response q(t), rotations and translations on two y-axes."""
    t = np.asarray(group["response/t"].data)
    resp = group["response/q"]
    q = np.asarray(resp.data).real.reshape(len(t), -1)
    labels = resp.labels[1] if resp.labels and resp.labels[1] else tuple(f"q{k + 1}" for k in range(q.shape[1]))
    units = np.asarray(resp.units) if not isinstance(resp.units, str) else np.full(q.shape, resp.units)
    col_units = [str(units.reshape(q.shape)[0, k]) if units.size == q.size else str(resp.units)
                 for k in range(q.shape[1])]
    rotational = [u == "rad" or lab.startswith(("φ", "ζ")) for lab, u in zip(labels, col_units)]
    twin = ax.twinx() if any(rotational) and not all(rotational) else None
    for k in range(q.shape[1]):
        target = twin if (twin is not None and rotational[k]) else ax
        target.plot(t, q[:, k], "--" if rotational[k] else "-", label=labels[k])
    ax.set_xlabel(f"t ({units_text(group['response/t'].units) or 's'})")
    ax.set_ylabel("translation (m)" if twin is not None else f"q ({col_units[0]})")
    if twin is not None:
        twin.set_ylabel("rotation (rad), dashed")
        handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper right")
    else:
        ax.legend(fontsize=8)
    ax.set_title(f"{name}: free response — {group.attrs.get('verdict', '')}", fontsize=10)
    ax.grid(True, alpha=0.3)


def _draw_cone(ax, group: Group, name: str) -> None:
    """Side view of the COG sphere with the stable directions shaded, and λ_min over β_g."""
    import textwrap

    table = group["sweep"]
    beta = np.asarray(table["beta_g"].data)
    lam = np.asarray(table["min_eigenvalue"].data)
    fig = ax.figure
    ax.remove()
    side, curve = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.3]})
    # side view: β_g from +z, drawn in the plane through the vertical; stable where λ_min > 0
    r = 1.0
    t = np.linspace(0, np.pi, 361)
    stable = np.interp(t, beta, (lam > 0).astype(float)) > 0.5
    for sign in (+1, -1):
        x, z = sign * r * np.sin(t), r * np.cos(t)
        side.plot(x, z, color="0.6", lw=0.8)
        for k in range(len(t) - 1):
            if stable[k]:
                side.fill([0, x[k], x[k + 1]], [0, z[k], z[k + 1]], color="#a8e0a8", lw=0)
            else:
                side.fill([0, x[k], x[k + 1]], [0, z[k], z[k + 1]], color="#f4a6a6", lw=0)
    side.plot([-1.2, 1.2], [0, 0], color="k", lw=2, label="contact plane")
    cog = group.attrs.get("cog_beta_g_deg")
    if isinstance(cog, (float, int)):
        b = np.radians(cog)
        side.plot([np.sin(b)], [np.cos(b)], "o", color="k", ms=7, label=f"COG (β_g = {cog:.1f}°)")
    side.set_aspect("equal")
    side.set_xlim(-1.3, 1.3)
    side.set_ylim(-1.3, 1.3)
    side.set_xticks([])
    side.set_yticks([])
    side.set_title("COG directions: green stable, red unstable\n(vertical section, +z up)", fontsize=9)
    side.legend(fontsize=7, loc="lower center")
    curve.plot(np.degrees(beta), lam, "-", color="tab:blue", label="smallest Hessian eigenvalue")
    curve.axhline(0, color="k", lw=0.8)
    curve.fill_between(np.degrees(beta), lam, 0, where=lam > 0, color="#a8e0a8", alpha=0.6, label="stable")
    star = group.attrs.get("beta_g_star")
    if isinstance(star, (float, int)) and np.isfinite(star):
        curve.axvline(np.degrees(star), ls="--", color="tab:red", label=f"β_g* = {np.degrees(star):.2f}°")
    curve.set_xlabel("β_g from the upward vertical (deg)")
    curve.set_ylabel(f"λ_min ({units_text(table['min_eigenvalue'].units)})")
    curve.legend(fontsize=7)
    curve.grid(True, alpha=0.3)
    text = str(group.attrs.get("stable_cone", group.attrs.get("verdict", "")))
    fig.suptitle(f"{name}: " + textwrap.fill(text, 95), fontsize=9)
