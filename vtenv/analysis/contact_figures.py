"""The contact study's figures: geometry.png, conicity.png and contact_points.png of a
:class:`~vtenv.analysis.contact_study.ContactResult` (PNG bytes, drawn with :mod:`vtenv.plotting`).
"""

from __future__ import annotations

import numpy as np

from vtenv.analysis.contact_study import ContactResult


def _broken(x: np.ndarray, values: np.ndarray, breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN after the indices ``breaks`` so a line is not drawn across a jump."""
    if breaks.size == 0:
        return x, values
    return np.insert(x, breaks + 1, np.nan), np.insert(values, breaks + 1, np.nan)


def _jump_indices(points: np.ndarray) -> np.ndarray:
    from vtenv.physics.contact.characteristics import JUMP_THRESHOLD

    return np.nonzero(np.abs(np.diff(points)) > JUMP_THRESHOLD)[0]


def _mark_flange(ax, result: ContactResult) -> None:
    """Shade the shifts beyond the flange-climb limit."""
    if result.flange_climb is None:
        return
    limit = result.flange_climb * 1e3
    edge = float(np.max(np.abs(result.table.lateral))) * 1e3
    if limit >= edge:
        return
    for lo, hi in ((limit, edge), (-edge, -limit)):
        ax.axvspan(lo, hi, color="0.85", alpha=0.6, lw=0, zorder=0)


def geometry_png(result: ContactResult, title: str) -> bytes:
    from vtenv import plotting

    t = result.table
    y = t.lateral * 1e3
    jl = _jump_indices(t.wheel_contact_lateral_left)
    jr = _jump_indices(t.wheel_contact_lateral_right)
    both = np.union1d(jl, jr)
    with plotting.figure(2, 2, width=10.0, height=7.0, sharex=True, title=title) as (fig, axes):
        ax = axes[0, 0]
        ax.plot(*_broken(y, t.rolling_radius_difference * 1e3, both), color="k")
        ax.set_ylabel(r"$\Delta r = r_L - r_R$ [mm]")
        ax.set_title("rolling radius difference")
        ax = axes[0, 1]
        for name, angle, breaks, colour in (
            ("left", t.contact_angle_left, jl, plotting.LEFT_COLOUR),
            ("right", t.contact_angle_right, jr, plotting.RIGHT_COLOUR),
        ):
            ax.plot(*_broken(y, np.degrees(angle), breaks), color=colour, label=f"{name} wheel")
        ax.axhline(45.0, color="0.4", lw=0.8, ls=":", label="45 deg (flange contact)")
        ax.set_ylabel(r"contact angle $\gamma$ [deg]")
        ax.set_title("contact angle (positive leaning to the track centre)")
        ax.legend(loc="upper center")
        for ax, points, what, ylabel in (
            (
                axes[1, 0],
                (t.wheel_contact_lateral_left, t.wheel_contact_lateral_right),
                "contact point on the wheel",
                "from tape circle [mm]\n(+ field side, - flange)",
            ),
            (
                axes[1, 1],
                (t.rail_contact_lateral_left, t.rail_contact_lateral_right),
                "contact point on the rail",
                "from rail profile origin [mm]\n(+ field side, - gauge side)",
            ),
        ):
            for name, values, breaks, colour in (
                ("left", points[0], jl, plotting.LEFT_COLOUR),
                ("right", points[1], jr, plotting.RIGHT_COLOUR),
            ):
                ax.plot(*_broken(y, values * 1e3, breaks), color=colour, label=f"{name} wheel")
            ax.set_title(what)
            ax.set_ylabel(ylabel)
            ax.set_xlabel("wheelset lateral shift y [mm] (+ to the left)")
            ax.legend(loc="best")
        for ax in axes.flat:
            _mark_flange(ax, result)
        if result.flange_climb is not None and result.flange_climb < np.max(np.abs(t.lateral)):
            axes[0, 0].text(
                0.99,
                0.02,
                "grey: flange climbing",
                transform=axes[0, 0].transAxes,
                ha="right",
                va="bottom",
                fontsize=7,
                color="0.35",
            )
        return plotting.png_bytes(fig)


def conicity_png(result: ContactResult, title: str) -> bytes:
    from vtenv import plotting

    with plotting.figure(1, 1, width=6.5, height=4.2, title=title) as (fig, ax):
        if result.amplitudes.size:
            ax.plot(result.amplitudes * 1e3, result.conicity, "o-", color="k", ms=3.5)
            at3 = result.conicity_at(3e-3)
            if at3 is not None:
                ax.plot(
                    [3.0],
                    [at3],
                    "o",
                    color="tab:orange",
                    ms=7,
                    zorder=3,
                    label=rf"$\lambda_e$(3 mm) = {at3:.3f}",
                )
                ax.legend(loc="best")
        else:
            ax.text(
                0.5, 0.5, "no amplitude below flange contact", ha="center", transform=ax.transAxes
            )
        ax.set_xlabel("amplitude of wheelset lateral motion A [mm]")
        ax.set_ylabel(r"equivalent conicity $\lambda_e$ [-]")
        ax.set_xlim(0.0, None)
        ax.set_ylim(0.0, None)
        note = f"roll {result.job.roll}; EN 15302 harmonic linearisation of $\\Delta r$"
        if result.flange_climb is not None:
            note += (
                f"\namplitudes stop below flange climb at |y| = {result.flange_climb * 1e3:.1f} mm"
            )
        ax.text(
            0.99,
            0.02,
            note,
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=7,
            color="0.35",
        )
        return plotting.png_bytes(fig)


def contact_points_png(result: ContactResult, title: str) -> bytes:
    """Wheel and rail sections of the centred wheelset in the track frame, with contact points."""
    from vtenv import plotting

    pair, t = result.pair, result.table
    wheel, rail = result.wheel_profile, result.rail_profile
    y = t.lateral
    i0 = int(np.argmin(np.abs(y)))

    def wheel_height(u):
        return np.interp(u, pair.wheel.lateral, pair.wheel.height)

    def rail_height(v):
        return np.interp(v, pair.rail.lateral, pair.rail.height)

    # Wheel drawn so that the centred wheelset just touches at its contact point.
    z0 = float(
        rail_height(t.rail_contact_lateral_left[i0])
        + wheel_height(t.wheel_contact_lateral_left[i0])
    )
    edge = float(np.max(np.abs(y)))
    reach = [v for v in (result.flange_onset, result.flange_climb) if v is not None]
    largest = min([*reach, edge])
    middle = 3e-3 if 3e-3 < 0.75 * largest else 0.5 * largest
    wanted = (-largest, -middle, 0.0, middle, largest)
    shifts = sorted({int(np.argmin(np.abs(y - s))) for s in wanted}, key=lambda i: y[i])
    colours = [_shift_colour(k, len(shifts)) for k in range(len(shifts))]
    with plotting.figure(1, 2, width=12.0, height=4.0, title=title) as (fig, axes):
        for ax, side, name in ((axes[0], 1.0, "left"), (axes[1], -1.0, "right")):
            wy = side * (pair.tape_lateral + wheel.lateral) * 1e3
            wz = (z0 - wheel.height) * 1e3
            ry = side * (pair.rail_origin_lateral + rail.lateral) * 1e3
            rz = rail.height * 1e3
            top = max(np.max(wz), 0.0) + 12.0
            bottom = min(np.min(rz), np.min(wz)) - 4.0
            ax.fill_between(wy, wz, top, color="0.88", lw=0)
            ax.plot(wy, wz, color="0.2", lw=1.2, label=f"wheel {result.job.wheel}")
            ax.fill_between(ry, rz, bottom, color="0.75", lw=0)
            ax.plot(ry, rz, color="0.0", lw=1.2, label=f"rail {result.job.rail}")
            tape = side * pair.tape_lateral * 1e3
            ax.plot([tape, tape], [z0 * 1e3 - 2.0, top], color="0.4", lw=0.8, ls="--")
            ax.annotate(
                "tape circle",
                (tape, top - 1.0),
                xytext=(4, 0),
                textcoords="offset points",
                fontsize=7,
                va="top",
                ha="left",
                color="0.3",
            )
            gauge_y = side * 0.5 * pair.gauge * 1e3
            ax.plot([gauge_y], [-14.0], "x", color="0.3", ms=6, label="gauge point (14 mm)")
            wheel_points = (
                t.wheel_contact_lateral_left if side > 0 else t.wheel_contact_lateral_right
            )
            rail_points = t.rail_contact_lateral_left if side > 0 else t.rail_contact_lateral_right
            for colour, i in zip(colours, shifts, strict=True):
                u, v = wheel_points[i], rail_points[i]
                ax.plot(
                    side * (pair.rail_origin_lateral + v) * 1e3,
                    rail_height(v) * 1e3,
                    "o",
                    color=colour,
                    ms=6,
                    mec="k",
                    mew=0.5,
                    zorder=4,
                )
                ax.plot(
                    side * (pair.tape_lateral + u) * 1e3,
                    (z0 - wheel_height(u)) * 1e3,
                    "^",
                    color=colour,
                    ms=6,
                    mec="k",
                    mew=0.5,
                    zorder=4,
                    label=f"y = {y[i] * 1e3:+.1f} mm",
                )
            ax.set_aspect("equal")
            ax.set_ylim(bottom, top)
            lo, hi = np.min(np.r_[wy, ry]), np.max(np.r_[wy, ry])
            ax.set_xlim(hi + 3.0, lo - 3.0)  # Y to the left: viewed in the direction of travel
            ax.set_xlabel("track lateral Y [mm] (+ to the left; viewed in the direction of travel)")
            ax.set_ylabel("height above top of rail Z [mm]")
            centre = "right" if side > 0 else "left"
            ax.set_title(f"{name} wheel and rail (track centre to the {centre})")
        handles, labels = axes[0].get_legend_handles_labels()
        from matplotlib.lines import Line2D

        handles += [
            Line2D([], [], ls="", marker="o", color="w", mec="k", label="on the rail"),
            Line2D(
                [], [], ls="", marker="^", color="w", mec="k", label="on the wheel (drawn centred)"
            ),
        ]
        fig.legend(
            handles=handles,
            loc="outside lower center",
            ncol=5,
            fontsize=7,
            title="contact points of the wheelset shifted by y",
            title_fontsize=8,
        )
        return plotting.png_bytes(fig)


def _shift_colour(k: int, n: int):
    from matplotlib import colormaps

    return colormaps["viridis"](0.1 + 0.8 * k / max(n - 1, 1))


__all__ = ["conicity_png", "contact_points_png", "geometry_png"]
