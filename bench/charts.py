#!/usr/bin/env python3
"""strata-bench's charts and report: reads DIR/results.json and writes into DIR

  pareto-<scene>.png      error against frame time, every method and parameter a point, exact
                          runs in their own band, the Pareto frontier drawn and explained (one
                          chart per scene of the "methods" group)
  params-<scene>.png      error against layers / K (peel, dual-peel, kbuffer) and per stipple pattern
  scaling-resolution.png  time against pixels, log-log, fitted slope per method in the legend
  scaling-triangles.png   time against triangles
  scaling-depth.png       time against mean depth complexity
  envmap-resolution.png   reflection error against the environment map's size, per parameterization
  object-size.png         reflection error against the reflective object's scale
  headline.md             the headline ratios as a Markdown table (the README's benchmark table)
  FILE of --results-doc   (optional) the whole run as a Markdown page: machine, device, PoCL,
                          revision and date, the headline table, every method on the headline
                          and reflection scenes (`./scripts/run bench-suite` writes docs/results.md)
  index.html              the static report: headline table, charts, per scene each method's image
                          beside its error heat map

Every chart names its scene in words, keeps one colour and marker per method family
(FAMILY_STYLE), has a legend, states its axes' units, and places point labels without overlaps
(tests/charts_test.py checks them from the figures' text boxes).

Usage: python3 bench/charts.py DIR [--results-doc FILE]
       (strata-bench runs it after a suite and after a merge)
"""
import html
import json
import math
import os
import re
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator  # noqa: E402

HEADLINE_SCENES = ["quads-64-0@1024x768", "quads-64-4000@1024x768"]
# The heat maps' full scale (bench/strata_bench.cpp, kHeatFullScale).
HEAT_FULL_SCALE = 0.25
ERROR_UNIT = "linear premultiplied RGBA, 0–1 = black–white"

# One colour and one marker per method family, the same in every chart (a reader learns them
# once). Baselines are black/grey with square/diamond markers.
FAMILY_STYLE = {
    "opaque": ("#7f7f7f", "v"),
    "abuffer": ("#1f77b4", "o"),
    "peel": ("#ff7f0e", "^"),
    "peel-classic": ("#8c564b", "<"),
    "dual-peel": ("#2ca02c", ">"),
    "kbuffer": ("#9467bd", "p"),
    "wboit": ("#e377c2", "h"),
    "mboit": ("#ff9896", "H"),
    "stipple": ("#bcbd22", "X"),
    "sorted": ("#17becf", "P"),
    "convex": ("#d62728", "*"),
    "bsp": ("#393b79", "d"),
    "llvmpipe-peel": ("#000000", "s"),
    "cpu-exact": ("#555555", "D"),
    "embree-allhits": ("#333333", "^"),
    "llvmpipe-linked-list": ("#111111", "v"),
    "llvmpipe-wboit": ("#777777", "P"),
}
FAMILY_WORDS = {
    "opaque": "opaque (front-most fragment)",
    "abuffer": "abuffer (exact)",
    "peel": "peel (depth peeling)",
    "peel-classic": "peel-classic (by depth alone)",
    "dual-peel": "dual-peel",
    "kbuffer": "kbuffer (K fragments)",
    "wboit": "wboit (weighted blended)",
    "mboit": "mboit (moment-based)",
    "stipple": "stipple (screen-door)",
    "sorted": "sorted (per-object order)",
    "convex": "convex (back, then front faces)",
    "bsp": "bsp (BSP tree)",
    "llvmpipe-peel": "baseline: Mesa llvmpipe peeling",
    "cpu-exact": "baseline: C++ exact, 1 thread",
    "embree-allhits": "baseline: Embree 3 all-hits",
    "llvmpipe-linked-list": "baseline: llvmpipe per-pixel linked list",
    "llvmpipe-wboit": "baseline: llvmpipe WBOIT",
}
# Reflection charts' series by environment map parameterization.
ENV_STYLE = {"latlong": ("#1f77b4", "o"), "cube": ("#ff7f0e", "s"), "sphere": ("#2ca02c", "^"), "": ("#7f7f7f", "v")}
FRONTIER_COLOUR = "#d62728"


def slug(s):
    return re.sub(r"[^A-Za-z0-9]", "-", s)


BASELINES = ("llvmpipe-peel", "cpu-exact", "embree-allhits", "llvmpipe-linked-list", "llvmpipe-wboit")


def is_baseline(r):
    return r["method"] in BASELINES


def style(method):
    return FAMILY_STYLE.get(method, ("#7f7f7f", "o"))


def scene_words(r, with_size=True, with_scale=True):
    """The run's scene in words: what it is, how many triangles, the image size."""
    fam, key = r["scene"], r["scene_key"].split("@")[0]
    parts = key.split("-")
    nums = [int(p) for p in re.findall(r"(?<![a-z])(\d+)(?![a-z\d])", key.replace("views", "v"))]
    if fam == "quads" and len(nums) >= 2:
        words = "%d large overlapping transparent quads" % nums[0]
        if nums[1]:
            words += " and %d small triangles" % nums[1]
    elif fam == "orbit" and len(nums) >= 2:
        views = re.search(r"(\d+)views", key)
        words = "camera orbit around %d overlapping quads%s" % (
            nums[0], (" and %d small triangles" % nums[1]) if nums[1] else "")
        if views:
            words += " (%s views)" % views.group(1)
    elif fam == "interpenetrating":
        words = "%s interpenetrating transparent quads" % (parts[1] if len(parts) > 1 else "")
    elif fam == "coplanar":
        words = "coplanar transparent quads (%s)" % (parts[1].replace("x", " stacks of ") if len(parts) > 1 else "")
    else:
        words = {"bunny": "Stanford bunny (transparent)", "suzanne": "Suzanne (transparent)",
                 "cornell": "Cornell box (transparent)", "foliage": "alpha-tested foliage and textured glass", "planar-mirror": "planar mirror example",
                 "cube-envmap": "cube environment-map example", "sphere-envmap": "sphere environment-map example",
                 "dynamic-envmap": "dynamic environment-map example",
                 "room-envmap": "box-projected room environment-map example"}.get(fam, fam)
    scale = re.search(r"scale([0-9.]+)", key)
    if scale and with_scale:
        words += ", reflective ball ×%s" % scale.group(1)
    if not with_size:
        return words
    return "%s: %s triangles, %d×%d pixels" % (words, format(r["triangles"], ","), r["width"], r["height"])


def pareto(points):
    """Points (time, error, ...) not dominated by a faster-or-equal point with lower-or-equal error."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p[0], p[1])):
        if p[1] < best:
            front.append(p)
            best = p[1]
    return front


def loglog_slope(xs, ys):
    pts = [(math.log10(x), math.log10(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return None
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    if sxx == 0:
        return None
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


def error_axis(ax, values):
    """Log error axis; where some errors are exactly 0, a symmetric-log axis whose bottom tick is
    a true 0 (labelled "0 (exact)") instead of a made-up floor."""
    nonzero = [v for v in values if v > 0]
    if len(nonzero) == len(values) or not nonzero:
        ax.set_yscale("log")
        return
    lin = 10 ** math.floor(math.log10(min(nonzero)))
    ax.set_yscale("symlog", linthresh=lin, linscale=0.3)
    ax.set_ylim(bottom=0)
    top = 10 ** math.ceil(math.log10(max(nonzero)))
    ticks = [0.0]
    t = lin
    while t <= top * 1.0001:
        ticks.append(t)
        t *= 10
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.set_yticklabels(["0 (exact)"] + ["$10^{%d}$" % round(math.log10(x)) for x in ticks[1:]])


class LabelPlacer:
    """Places point labels so that no two text boxes overlap, nor a label and a marker, inside the
    axes: for each point the nearest free spot on rings of growing radius (with a leader line
    when it is not beside the point). Labels that find no spot are returned to be listed beside
    the chart instead."""

    RADII = (5, 10, 16, 24, 34, 46, 60, 76)
    ANGLES = (20, -20, 60, -60, 90, -90, 120, -120, 160, -160, 0, 180)

    def __init__(self, fig):
        self.fig = fig
        fig.canvas.draw()
        self.renderer = fig.canvas.get_renderer()
        self.taken = []  # display-space boxes: labels and markers

    def add_markers(self, ax, xs, ys, size_px=5):
        for x, y in zip(xs, ys):
            px, py = ax.transData.transform((x, y))
            self.taken.append((px - size_px, py - size_px, px + size_px, py + size_px))

    @staticmethod
    def overlaps(a, b, pad=1.0):
        return not (a[2] + pad <= b[0] or b[2] + pad <= a[0] or a[3] + pad <= b[1] or b[3] + pad <= a[1])

    def place(self, ax, text, x, y, fontsize=7):
        frame = ax.get_window_extent(self.renderer)
        for r in self.RADII:
            for ang in self.ANGLES:
                dx, dy = r * math.cos(math.radians(ang)), r * math.sin(math.radians(ang))
                ha = "left" if dx > 1 else "right" if dx < -1 else "center"
                va = "bottom" if dy > 1 else "top" if dy < -1 else "center"
                ann = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=fontsize,
                                  ha=ha, va=va, annotation_clip=False)
                bb = ann.get_window_extent(self.renderer)
                box = (bb.x0, bb.y0, bb.x1, bb.y1)
                inside = box[0] >= frame.x0 + 1 and box[2] <= frame.x1 - 1 and box[1] >= frame.y0 + 1 and \
                    box[3] <= frame.y1 - 1
                if inside and not any(self.overlaps(box, t) for t in self.taken):
                    if r > 16:
                        ann.remove()
                        ann = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points",
                                          fontsize=fontsize, ha=ha, va=va, annotation_clip=False,
                                          arrowprops=dict(arrowstyle="-", color="#999999", lw=0.6,
                                                          shrinkA=0, shrinkB=3))
                    ann.set_gid("point-label")
                    self.taken.append(box)
                    return ann
                ann.remove()
        return None


def make_pareto_figure(scene, runs):
    """Error against frame time for every method and parameter on one scene; exact runs in
    their own band below the log axis."""
    r0 = runs[0]
    reference = "ray-traced reference" if r0.get("reference") == "raytrace" else "exact reference"
    exact = [r for r in runs if r["error"]["rmse"] == 0]
    inexact = [r for r in runs if r["error"]["rmse"] > 0]
    fig = plt.figure(figsize=(13, 8.2))
    gs = fig.add_gridspec(2, 2, height_ratios=[5, 1.1], width_ratios=[4, 1.1], hspace=0.06, wspace=0.03,
                          left=0.08, right=0.99, top=0.9, bottom=0.16)
    ax = fig.add_subplot(gs[0, 0])
    band = fig.add_subplot(gs[1, 0], sharex=ax)
    side = fig.add_subplot(gs[:, 1])
    side.axis("off")

    def draw(axis, r, y):
        colour, marker = style(r["method"])
        t = r["ms"]["median"]
        axis.errorbar([t], [y], xerr=[[t - r["ms"]["min"]], [r["ms"]["max"] - t]], linestyle="none", capsize=2,
                      marker=marker, markersize=7 if is_baseline(r) else 6.5, color=colour,
                      markeredgecolor="black" if is_baseline(r) else colour, elinewidth=0.8)

    for r in inexact:
        draw(ax, r, r["error"]["rmse"])
    for r in exact:
        draw(band, r, 0.5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    if inexact:
        lo = min(r["error"]["rmse"] for r in inexact)
        hi = max(r["error"]["rmse"] for r in inexact)
        ax.set_ylim(10 ** (math.floor(math.log10(lo)) - 0.1), 10 ** (math.ceil(math.log10(hi)) + 0.1))
    times = [r["ms"]["min"] for r in runs] + [r["ms"]["max"] for r in runs]
    ax.set_xlim(min(times) / 1.35, max(times) * 1.6)
    band.set_ylim(0, 1)
    band.set_yticks([])
    band.set_ylabel("exact\n(RMSE 0)", rotation=0, ha="right", va="center", fontsize=9)
    ax.tick_params(which="both", labelbottom=False)
    plain = FuncFormatter(lambda v, _: "%g" % v)
    band.xaxis.set_major_formatter(plain)
    band.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: "%g" % v if str("%g" % v)[0] in "25" else ""))
    if not exact:
        band.text(0.5, 0.5, "no run matches the reference exactly", transform=band.transAxes, ha="center",
                  va="center", fontsize=8, color="#777777")
    ax.grid(True, which="both", alpha=0.25)
    band.grid(True, which="both", axis="x", alpha=0.25)
    band.set_facecolor("#f3f7fb")

    # The Pareto frontier of strata's own methods (baselines excluded), exact runs included.
    front = pareto([(r["ms"]["median"], r["error"]["rmse"], r) for r in runs if not is_baseline(r)])
    fx, fy = [], []
    for t, e, r in front:
        if e == 0:
            if fx:
                fx.append(t)
                fy.append(fy[-1])
            ax.plot(fx + [t], fy + [ax.get_ylim()[0]], "-", color=FRONTIER_COLOUR, alpha=0.7, lw=1.4, zorder=0)
            band.plot([t, t], [1, 0.5], "-", color=FRONTIER_COLOUR, alpha=0.7, lw=1.4, zorder=0)
            fx = []
            break
        if fx:
            fx.append(t)
            fy.append(fy[-1])
        fx.append(t)
        fy.append(e)
    if fx:
        ax.plot(fx + [ax.get_xlim()[1]], fy + [fy[-1]], "-", color=FRONTIER_COLOUR, alpha=0.7, lw=1.4, zorder=0)
    for t, e, r in front:
        (band if e == 0 else ax).plot([t], [0.5 if e == 0 else e], "o", markersize=13, markerfacecolor="none",
                                      markeredgecolor=FRONTIER_COLOUR, markeredgewidth=1.2, zorder=0)

    ax.set_title("%s\nerror against frame time, every method and parameter: lower left is better" % scene_words(r0),
                 fontsize=11)
    ax.set_ylabel("RMSE against the %s\n(%s; log scale)" % (reference, ERROR_UNIT))
    band.set_xlabel("frame time in ms: median of the timed frames after a warm-up (log scale; bars: min–max)")
    ax.text(0.01, 0.015, "← faster    ↓ more accurate", transform=ax.transAxes, fontsize=8, color="#555555",
            ha="left", va="bottom")

    # legend: one entry per method family present, the frontier, the exact band
    families = [m for m in FAMILY_STYLE if any(r["method"] == m for r in runs)]
    families += sorted({r["method"] for r in runs} - set(families))
    handles = []
    for m in families:
        colour, marker = style(m)
        handles.append(Line2D([], [], linestyle="none", marker=marker, color=colour, markersize=7,
                              markeredgecolor="black" if m in BASELINES else colour,
                              label=FAMILY_WORDS.get(m, m)))
    handles.append(Line2D([], [], color=FRONTIER_COLOUR, alpha=0.7, lw=1.4, marker="o", markerfacecolor="none",
                          markersize=11, label="Pareto frontier (strata methods)"))
    legend = side.legend(handles=handles, loc="upper left", fontsize=8, title="method family", title_fontsize=9,
                         frameon=False, borderaxespad=0)

    # point labels, placed without overlaps; any that find no room are listed beside the chart
    placer = LabelPlacer(fig)
    placer.add_markers(ax, [r["ms"]["median"] for r in inexact], [r["error"]["rmse"] for r in inexact])
    placer.add_markers(band, [r["ms"]["median"] for r in exact], [0.5] * len(exact))
    note = ax.texts[0].get_window_extent(placer.renderer)
    placer.taken.append((note.x0, note.y0, note.x1, note.y1))
    unplaced = []
    order = sorted(runs, key=lambda r: (r["error"]["rmse"] == 0, r["ms"]["median"]))
    for r in order:
        e = r["error"]["rmse"]
        if not placer.place(band if e == 0 else ax, r["label"], r["ms"]["median"], 0.5 if e == 0 else e):
            unplaced.append(r)
    if unplaced:
        lines = ["%s: %.3g ms, RMSE %s" % (r["label"], r["ms"]["median"], "0" if r["error"]["rmse"] == 0 else
                                           "%.2g" % r["error"]["rmse"]) for r in unplaced]
        fig.canvas.draw()
        lb = legend.get_window_extent(placer.renderer).transformed(side.transAxes.inverted())
        side.text(0, lb.y0 - 0.03, "not labelled on the chart:\n" + "\n".join(lines), transform=side.transAxes,
                  fontsize=7, va="top", ha="left", gid="unplaced-labels")

    caption = ("Each point is one method with one set of parameters, rendering this scene on PoCL's CPU device. "
               "Across: the frame time. Up: the image's RMSE against the %s, over every pixel and channel (%s). "
               "Runs that match the reference exactly (RMSE 0) sit in the shaded band \"exact\" below the axis. "
               "Lower left is better: faster and more accurate. The red line and rings are the Pareto frontier: the "
               "strata methods that no other strata method beats in both time and error at once; every other point "
               "is slower, or less accurate, than some point on it. Black and grey markers are baselines, not on "
               "the frontier." % (reference, ERROR_UNIT))
    fig.text(0.08, 0.015, textwrap.fill(caption, 175), fontsize=8, va="bottom", ha="left", gid="caption")
    return fig


def chart_pareto(out, scene, runs):
    fig = make_pareto_figure(scene, runs)
    name = "pareto-%s.png" % slug(scene)
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name


def make_params_figure(scene, runs):
    series = {}
    for r in runs:
        if r["method"] in ("peel", "dual-peel", "kbuffer") and r["params"]["tolerance"] == 0:
            n = r["params"]["layers"] if r["params"]["layers"] > 0 else r["layers"]
            series.setdefault(r["method"], []).append((n, r["error"]["rmse"], r["params"]["layers"] == 0))
    stipple = [(r["params"]["pattern"], r["error"]["rmse"]) for r in runs if r["method"] == "stipple"]
    if not any(len(v) > 1 for v in series.values()) and len(stipple) < 2:
        return None
    fig, (a, b) = plt.subplots(1, 2, figsize=(11.5, 5), gridspec_kw={"width_ratios": [2, 1]})
    values = []
    done = {}  # (x, y) of the runs peeled until done -> their families: one label per point
    for m, pts in sorted(series.items()):
        pts.sort()
        colour, marker = style(m)
        a.plot([p[0] for p in pts], [p[1] for p in pts], "-", marker=marker, color=colour,
               label=FAMILY_WORDS.get(m, m))
        values += [p[1] for p in pts]
        for p in pts:
            if p[2]:
                done.setdefault((p[0], p[1]), []).append(m)
    a.set_xscale("log", base=2)
    error_axis(a, values)
    for i, ((x, y), ms) in enumerate(sorted(done.items())):
        a.annotate("until done (%s)" % ", ".join(ms), (x, y), textcoords="offset points", xytext=(-6, 10 + 12 * i),
                   ha="right", fontsize=7, gid="point-label",
                   arrowprops=dict(arrowstyle="-", color="#999999", lw=0.6, shrinkA=0, shrinkB=3))
    a.set_xlabel("layers peeled (peel, dual-peel) or K, fragments kept per pixel (kbuffer); log scale")
    a.set_ylabel("RMSE against the exact reference\n(%s)" % ERROR_UNIT)
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8, title="method family", title_fontsize=8)
    if stipple:
        colour, _ = style("stipple")
        b.bar([p[0] for p in stipple], [p[1] for p in stipple], color=colour, label=FAMILY_WORDS["stipple"])
        error_axis(b, [p[1] for p in stipple])
        b.set_title("stipple: by pattern", fontsize=9)
        b.set_xlabel("stipple pattern")
        b.set_ylabel("RMSE (%s)" % ERROR_UNIT)
        b.legend(fontsize=8)
    else:
        b.axis("off")
    fig.suptitle("%s\nerror against the number of layers or fragments kept, and against the stipple pattern: lower "
                 "is better" % scene_words(runs[0]), fontsize=11)
    fig.tight_layout()
    return fig


def chart_params(out, scene, runs):
    fig = make_params_figure(scene, runs)
    if fig is None:
        return None
    name = "params-%s.png" % slug(scene)
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name


SCALING_WORDS = {"pixels": "pixels (width × height)", "triangles": "triangles in the scene",
                 "mean depth complexity": "mean depth complexity (fragments per covered pixel)"}


def sweep_words(rs, group):
    """What a sweep's runs have in common, and what varies, in words."""
    r0 = rs[0]
    size = "%d×%d pixels" % (r0["width"], r0["height"])
    tris = sorted({r["triangles"] for r in rs})
    span = (lambda lo, hi: format(lo, ",") if lo == hi else "%s to %s" % (format(lo, ","), format(hi, ",")))
    if group == "resolution":
        px = sorted({(r["width"] * r["height"], r["width"], r["height"]) for r in rs})
        return "%s: %s triangles, %d×%d to %d×%d pixels" % (scene_words(r0, with_size=False), span(tris[0], tris[-1]),
                                                            px[0][1], px[0][2], px[-1][1], px[-1][2])
    counts = [re.match(r"quads-(\d+)-(\d+)", r["scene_key"]) for r in rs]
    if all(counts):
        quads = sorted({int(m.group(1)) for m in counts})
        small = sorted({int(m.group(2)) for m in counts})
        parts = []
        if quads[-1] > 0:
            parts.append("%s large overlapping transparent quads" % span(quads[0], quads[-1]))
        if small[-1] > 0:
            parts.append("%s small transparent triangles" % span(small[0], small[-1]))
        return "%s: %s triangles, %s" % (" and ".join(parts), span(tris[0], tris[-1]), size)
    return "%s: %s triangles, %s" % (scene_words(r0, with_size=False, with_scale=False), span(tris[0], tris[-1]), size)


def make_scaling_figure(runs, group, xkey, xlabel):
    rs = [r for r in runs if r["group"] == group]
    if not rs:
        return None, {}
    fig, ax = plt.subplots(figsize=(9, 6))
    slopes = {}
    by = {}
    for r in rs:
        by.setdefault(r["label"], []).append(r)
    dashes = {}
    for label, pts in sorted(by.items(), key=lambda kv: (list(FAMILY_STYLE).index(kv[1][0]["method"])
                                                        if kv[1][0]["method"] in FAMILY_STYLE else 99, kv[0])):
        pts.sort(key=xkey)
        xs = [xkey(r) for r in pts]
        ys = [r["ms"]["median"] for r in pts]
        s = loglog_slope(xs, ys)
        slopes[label] = s
        method = pts[0]["method"]
        colour, marker = style(method)
        n = dashes.get(method, 0)  # several parameter sets of one family: one line style each
        dashes[method] = n + 1
        ax.errorbar(xs, ys, yerr=[[r["ms"]["median"] - r["ms"]["min"] for r in pts],
                                  [r["ms"]["max"] - r["ms"]["median"] for r in pts]],
                    marker=marker, color=colour, linestyle=["-", "--", ":", "-."][n % 4], capsize=2,
                    markeredgecolor="black" if is_baseline(pts[0]) else colour,
                    label="%s (slope %s)" % (label, "%.2f" % s if s is not None else "—"))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("%s (log scale)" % SCALING_WORDS.get(xlabel, xlabel))
    ax.set_ylabel("frame time in ms, median of the timed frames (log scale)")
    ax.set_title("%s\nframe time against %s (legend: slope of the log-log least-squares line; 1 = proportional)"
                 % (sweep_words(rs, group), xlabel), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, title="method (black/grey: baselines)", title_fontsize=8)
    fig.tight_layout()
    return fig, slopes


def chart_scaling(out, runs, group, xkey, xlabel):
    fig, slopes = make_scaling_figure(runs, group, xkey, xlabel)
    if fig is None:
        return None, {}
    name = "scaling-%s.png" % group
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name, slopes


def make_reflection_figure(runs, group, xkey, series_key, xlabel, logx):
    rs = [r for r in runs if r["group"] == group]
    if not rs:
        return None
    fig, ax = plt.subplots(figsize=(9, 5.5))
    by = {}
    for r in rs:
        by.setdefault(series_key(r), []).append(r)
    values = []
    for k, pts in sorted(by.items()):
        pts.sort(key=xkey)
        colour, marker = ENV_STYLE[k] if k in ENV_STYLE else style(pts[0]["method"])
        rm = [r["error"]["rmse"] for r in pts]
        over = [r["error"]["over_1_255"] for r in pts]
        values += rm + over
        ax.plot([xkey(r) for r in pts], rm, "-", marker=marker, color=colour, label="%s: RMSE" % k)
        ax.plot([xkey(r) for r in pts], over, "--", marker=marker, color=colour, alpha=0.6, markerfacecolor="none",
                label="%s: fraction of pixels off by more than 1/255" % k)
    if logx:
        ax.set_xscale("log", base=2)
    error_axis(ax, values)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("error against the ray-traced reference\n(RMSE: %s, HDR above 1; fraction: 0–1)" % ERROR_UNIT)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("%s\nreflection error against %s: lower is better" % (sweep_words(rs, group), xlabel.split(" (")[0]),
                 fontsize=10)
    fig.tight_layout()
    return fig


def chart_reflection(out, runs, group, xkey, series_key, xlabel, name, logx):
    fig = make_reflection_figure(runs, group, xkey, series_key, xlabel, logx)
    if fig is None:
        return None
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name


def fmt(v, spec="%.3g"):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return spec % v


def row_width_runs(runs):
    """The "row-width" group by (scene key, method, row width)."""
    return {(r["scene_key"], r["method"], r["row_width"]): r for r in runs
            if r["group"] == "row-width" and r.get("row_width")}


def row_width_headline(runs):
    """Headline rows of the "row-width" group: per row width, abuffer's share of the streaming
    bound on the quads scenes, wboit against abuffer there, and the demo's and the bunny's frames."""
    rw = row_width_runs(runs)
    rows = []
    for w in sorted({k[2] for k in rw}):
        for (scene, method, width), r in rw.items():
            if width != w or method != "abuffer":
                continue
            ms = r["ms"]
            if scene.startswith("quads"):
                rows.append(("%s at row width %d: abuffer fragments/s, of the streaming bound" % (scene, w),
                             "%.1f%%" % (100 * r["fraction_of_bound"]),
                             "%.1f ms (%.1f–%.1f); goal ≥ 60%%" % (ms["median"], ms["min"], ms["max"])))
                wb = rw.get((scene, "wboit", w))
                if wb:
                    rows.append(("%s at row width %d: wboit vs abuffer" % (scene, w),
                                 "%.2f×" % (ms["median"] / wb["ms"]["median"]),
                                 "abuffer %.1f ms, wboit %.1f ms (%.1f%% of the bound); of the minima %.2f× "
                                 "(less moved by the machine's load); goals ≥ 1.5× and ≥ 80%%" %
                                 (ms["median"], wb["ms"]["median"], 100 * wb["fraction_of_bound"],
                                  ms["min"] / wb["ms"]["min"])))
            else:
                goal = "; goal < 10 ms" if scene.startswith("demo") else ""
                rows.append(("%s at row width %d: abuffer frame" % (scene, w), "%.1f ms" % ms["median"],
                             "%.1f–%.1f ms over %d repeats%s" % (ms["min"], ms["max"], r["repeats"], goal)))
                if scene.startswith("bunny"):
                    sb = setup_and_binning(r)
                    if sb:
                        rows.append(("%s at row width %d: setup + binning" % (scene, w), "%.2f ms" % sb[0],
                                     "%.1f M triangles/s (%d triangles); of the stages' minima %.2f ms; "
                                     "goal < 1.5 ms (≥ 50 M triangles/s)" % (r["triangles"] / sb[0] / 1e3,
                                                                             r["triangles"], sb[1])))
    return rows


def setup_and_binning(run):
    """A run's setup + binning: the sums of its setup.* and bin.* stages' medians and minima (ms),
    or None when it has no such stages."""
    st = [s for s in run.get("stages", []) if s["name"].startswith(("setup.", "bin."))]
    if not st:
        return None
    return sum(s["ms"]["median"] for s in st), sum(s["ms"]["min"] for s in st)


def headline(runs, slopes):
    """Rows of (what, value, detail) for the headline table."""
    rows = []
    for scene in HEADLINE_SCENES:
        rs = {r["label"]: r for r in runs if r["group"] == "methods" and r["scene_key"] == scene}
        if not rs:
            continue
        ab, p8 = rs.get("abuffer"), rs.get("peel 8")
        gl0, gl8, cpu = rs.get("llvmpipe-peel"), rs.get("llvmpipe-peel 8"), rs.get("cpu-exact")
        if ab and gl0:
            rows.append(("%s: exact (abuffer) vs llvmpipe peeling until done" % scene,
                         "%.1f×" % (gl0["ms"]["median"] / ab["ms"]["median"]),
                         "%.1f ms vs %.0f ms (%d passes); goal ≥ 10×" % (ab["ms"]["median"], gl0["ms"]["median"], gl0["passes"])))
        if p8 and gl8:
            rows.append(("%s: peel 8 vs llvmpipe 8 passes" % scene, "%.1f×" % (gl8["ms"]["median"] / p8["ms"]["median"]),
                         "%.1f ms vs %.0f ms; goal ≥ 2×" % (p8["ms"]["median"], gl8["ms"]["median"])))
        if ab and cpu:
            rows.append(("%s: exact (abuffer) vs single-threaded C++ exact" % scene,
                         "%.1f×" % (cpu["ms"]["median"] / ab["ms"]["median"]),
                         "%.1f ms vs %.0f ms" % (ab["ms"]["median"], cpu["ms"]["median"])))
        if ab:
            rows.append(("%s: abuffer fragments/s, of the streaming bound" % scene, "%.1f%%" % (100 * ab["fraction_of_bound"]),
                         "%.0f M of %.0f M fragments/s" % (ab["fragments_per_second"] / 1e6, ab["streaming_bound_fps"] / 1e6)))
    rows += row_width_headline(runs)
    for group, what in (("resolution", "pixels"), ("triangles", "triangles"), ("depth", "depth complexity")):
        s = slopes.get(group, {})
        if s:
            rows.append(("time against %s, log-log slope" % what, ", ".join(
                "%s %.2f" % (k, v) for k, v in sorted(s.items()) if v is not None), ""))
    return rows


def results_doc(path, meta, runs, rows):
    """docs/results.md: one run's numbers with the machine they were measured on. The only
    place strata's documentation holds dated measurements; regenerated by every quick suite."""
    m, d, kb, sb = meta["machine"], meta["device"], meta["kernel_build"], meta["streaming_bound"]
    gl = meta.get("gl") or {}
    rev = meta["git"]["revision"]
    L = ["# Results", "",
         "Generated by `strata-bench --suite %s --results-doc` from the run's own numbers "
         "(`./scripts/run bench-suite` runs the quick suite so); do not edit by hand, rerun the suite. [benchmark.md](benchmark.md) explains the "
         "runs, the fields and the baselines; [performance.md](performance.md) what the numbers mean." % meta["suite"], "",
         "| | |", "|---|---|",
         "| date | %s |" % meta.get("started", "unknown"),
         "| revision | `%s`%s |" % (rev, " with uncommitted changes" if meta["git"].get("dirty") else ""),
         "| machine | %s, %s cores |" % (m["cpu_model"], m["cores"]),
         "| device | %s (%s, %s compute units) |" % (d["name"], d.get("version", ""), d.get("compute_units", "?")),
         "| PoCL | %s |" % meta["pocl_version"],
         "| OpenGL baseline | %s |" % (gl.get("renderer") or "unavailable"),
         "| runs | %d (shard %s), %.0f s |" % (len(runs), meta["shard"], meta.get("elapsed_s", float("nan"))),
         "| load average (1 min) at start, end | %s, %s (on %s cores; other work on the machine slows every number) |"
         % (fmt(meta.get("load_average_start"), "%.2f"), fmt(meta.get("load_average_end"), "%.2f"), m["cores"]),
         "| kernel build | cold %.0f ms, from PoCL's cache %.0f ms |" % (kb["cold_ms"], kb["cached_ms"]),
         "| streaming bound | %.0f M fragments/s (%d presorted layers of %d pixels, %.2f ms median), timed alone |"
         % (sb["fragments_per_second"] / 1e6, sb["layers"], sb["pixels"], sb["ms"]["median"]),
         "", "## Headline", "", "| measured | ratio | detail |", "|---|---|---|"]
    L += ["| %s | %s | %s |" % row for row in rows]
    scenes = []
    for r in runs:
        k = r["scene_key"]
        if r["group"] == "methods" and k not in scenes and (k in HEADLINE_SCENES or r["reference"] != "abuffer"):
            scenes.append(k)
    for k in scenes:
        rs = [r for r in runs if r["group"] == "methods" and r["scene_key"] == k]
        r0 = rs[0]
        L += ["", "## %s" % k, "",
              "%d triangles, %d×%d, %d view(s), mean depth complexity %.1f; error against %s." %
              (r0["triangles"], r0["width"], r0["height"], r0["views"], r0["mean_depth_complexity"], r0["reference"]), "",
              "| method | ms median (min–max) | passes | RMSE | max abs | pixels > 1/255 | of the bound |",
              "|---|---|---|---|---|---|---|"]
        for r in rs:
            L.append("| %s | %s (%s–%s) | %d | %s | %s | %.2f%% | %.1f%% |" % (
                r["label"], fmt(r["ms"]["median"]), fmt(r["ms"]["min"]), fmt(r["ms"]["max"]), r["passes"],
                fmt(r["error"]["rmse"]), fmt(r["error"]["max_abs"]), 100 * r["error"]["over_1_255"],
                100 * r["fraction_of_bound"]))
    cost = [r for r in runs if r["group"] == "mirror-cost"]
    if cost:
        L += ["", "## Cost of mirrors", "",
              "`%s` under `%s` at each reflection depth (0: the mirrors drawn as plain surfaces)." %
              (cost[0]["scene"], cost[0]["method"]), "",
              "| reflection depth | ms median (min–max) | ÷ depth 0 | pixels > 1/255 |", "|---|---|---|---|"]
        base = next((r["ms"]["median"] for r in cost if r["x"] == 0), None)
        for r in cost:
            L.append("| %g | %s (%s–%s) | %s | %.2f%% |" % (r["x"], fmt(r["ms"]["median"]), fmt(r["ms"]["min"]),
                     fmt(r["ms"]["max"]), "%.2f×" % (r["ms"]["median"] / base) if base else "—",
                     100 * r["error"]["over_1_255"]))
    mesh = [r for r in runs if r["group"] == "meshes"]
    if mesh:
        L += ["", "## Meshes against the strongest peers", "",
              "The same triangles for every system (unlit, alpha 0.35, eight colours); error against strata's "
              "exact method; the last column is the peer's time over strata `abuffer`'s.", "",
              "| scene | triangles | system | ms median (min–max) | pixels > 1/255 | ÷ abuffer |", "|---|---|---|---|---|---|"]
        base = {r["scene_key"]: r["ms"]["median"] for r in mesh if r["method"] == "abuffer"}
        for r in mesh:
            b = base.get(r["scene_key"])
            L.append("| %s | %d | %s | %s (%s–%s) | %.2f%% | %s |" % (
                r["scene_key"], r["triangles"], r["label"], fmt(r["ms"]["median"]), fmt(r["ms"]["min"]),
                fmt(r["ms"]["max"]), 100 * r["error"]["over_1_255"],
                "%.2f×" % (r["ms"]["median"] / b) if b else "—"))
    rw = [r for r in runs if r["group"] == "row-width" and r.get("row_width")]
    if rw:
        L += ["", "## Row widths", "",
              "The same scenes with the kernels at 8 lanes (256-bit vector units) and at 16 (512-bit ones), "
              "in this one run on this machine (the width the device does not have natively is "
              "emulated by the compiler); error against abuffer at the device's width, so an exact "
              "method's 0 says both widths give the same bits.", "",
              "| scene | method | row width | ms median (min–max) | of the bound | max abs |", "|---|---|---|---|---|---|"]
        for r in rw:
            L.append("| %s | %s | %d | %s (%s–%s) | %.1f%% | %s |" % (
                r["scene_key"], r["method"], r["row_width"], fmt(r["ms"]["median"]), fmt(r["ms"]["min"]),
                fmt(r["ms"]["max"]), 100 * r["fraction_of_bound"], fmt(r["error"]["max_abs"])))
    tex = [r for r in runs if r["group"] == "texture-cost"]
    if tex:
        L += ["", "## Cost of textures", "",
              "The same triangles and materials untextured and with every material textured (a 512×512 "
              "sRGB pattern, trilinear, texture coordinates projected per triangle).", "",
              "| scene | method | untextured ms median (min–max) | textured ms median (min–max) | ÷ untextured |",
              "|---|---|---|---|---|"]
        plain = {(r["scene_key"], r["label"]): r for r in tex if "-textured" not in r["scene_key"]}
        for r in tex:
            if "-textured" not in r["scene_key"]:
                continue
            p = plain.get((r["scene_key"].replace("-textured", ""), r["label"]))
            if not p:
                continue
            L.append("| %s | %s | %s (%s–%s) | %s (%s–%s) | %.2f× |" % (
                p["scene_key"], r["label"], fmt(p["ms"]["median"]), fmt(p["ms"]["min"]), fmt(p["ms"]["max"]),
                fmt(r["ms"]["median"]), fmt(r["ms"]["min"]), fmt(r["ms"]["max"]), r["ms"]["median"] / p["ms"]["median"]))
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def main():
    args = sys.argv[1:]
    doc = None
    if len(args) == 3 and args[1] == "--results-doc":
        doc = args[2]
        args = args[:1]
    if len(args) != 1:
        sys.exit("usage: charts.py RESULTS_DIR [--results-doc FILE]")
    out = args[0]
    with open(os.path.join(out, "results.json")) as f:
        data = json.load(f)
    meta, runs = data["meta"], data["runs"]
    scenes = []
    for r in runs:
        if r["group"] == "methods" and r["scene_key"] not in scenes:
            scenes.append(r["scene_key"])
    charts = []
    per_scene = {}
    for s in scenes:
        rs = [r for r in runs if r["group"] == "methods" and r["scene_key"] == s]
        names = [chart_pareto(out, s, rs)]
        p = chart_params(out, s, rs)
        if p:
            names.append(p)
        per_scene[s] = names
    slopes = {}
    for group, xkey, xlabel in (("resolution", lambda r: r["width"] * r["height"], "pixels"),
                                ("triangles", lambda r: r["triangles"], "triangles"),
                                ("depth", lambda r: r["mean_depth_complexity"], "mean depth complexity")):
        name, s = chart_scaling(out, runs, group, xkey, xlabel)
        if name:
            charts.append(name)
            slopes[group] = s
    for args in (("envmap-resolution", lambda r: r["params"]["env_size"], lambda r: r["params"]["env_kind"],
                  "environment map size (lat-long width, cube face, sphere side)", "envmap-resolution.png", True),
                 ("object-size", lambda r: r["params"]["object_scale"], lambda r: r["label"],
                  "scale of the reflective ball (1 = the example scene's)", "object-size.png", False)):
        name = chart_reflection(out, runs, *args)
        if name:
            charts.append(name)

    rows = headline(runs, slopes)
    with open(os.path.join(out, "headline.md"), "w") as f:
        f.write("| measured (suite %s, %s) | ratio | detail |\n|---|---|---|\n" % (meta["suite"], meta.get("started", "")))
        for row in rows:
            f.write("| %s | %s | %s |\n" % row)
    if doc:
        results_doc(doc, meta, runs, rows)

    e = html.escape
    h = ["<!doctype html><html><head><meta charset='utf-8'><title>strata-bench %s</title>" % e(meta["suite"]),
         "<style>body{font-family:sans-serif;margin:1.5em;max-width:1400px} table{border-collapse:collapse;font-size:13px}"
         " td,th{border:1px solid #ccc;padding:3px 6px;text-align:right} td:first-child,th:first-child{text-align:left}"
         " img.t{width:220px;image-rendering:pixelated} img.c{max-width:100%}</style></head><body>",
         "<h1>strata-bench: suite %s</h1>" % e(meta["suite"])]
    m, kb, sb = meta["machine"], meta["kernel_build"], meta["streaming_bound"]
    gl = meta.get("gl") or {}
    h.append("<p>%s, %s (%s cores); device %s, PoCL %s; %s; git %s%s; started %s, shard %s.<br>"
             "Kernel build: cold %.0f ms, cached %.0f ms (this process %.0f ms). Streaming bound: %.0f M fragments/s "
             "(%d presorted layers of %d pixels, %.2f ms median).</p>"
             % (e(m["hostname"]), e(m["cpu_model"]), m["cores"], e(meta["device"]["name"]), e(meta["pocl_version"]),
                e(gl.get("renderer", "no GL baseline")), e(meta["git"]["revision"]), " (modified)" if meta["git"]["dirty"] else "",
                e(meta.get("started", "")), e(meta["shard"]), kb["cold_ms"], kb["cached_ms"], kb["this_process_ms"],
                sb["fragments_per_second"] / 1e6, sb["layers"], sb["pixels"], sb["ms"]["median"]))
    h.append("<h2>Headline</h2><table><tr><th>measured</th><th>ratio</th><th>detail</th></tr>")
    for row in rows:
        h.append("<tr><td>%s</td><td>%s</td><td>%s</td></tr>" % tuple(e(x) for x in row))
    h.append("</table>")
    h.append("<h2>Scaling and reflections</h2>")
    for c in charts:
        h.append("<p><img class='c' src='%s'></p>" % e(c))
    h.append("<h2>Scenes</h2><p>Images are PNG (sRGB); heat maps show each pixel's largest channel error against "
             "the reference, black 0 through blue, red and yellow to white at %g or more.</p>" % HEAT_FULL_SCALE)
    for s in scenes:
        rs = [r for r in runs if r["group"] == "methods" and r["scene_key"] == s]
        h.append("<h3 id='%s'>%s</h3>" % (slug(s), e(s)))
        for c in per_scene[s]:
            h.append("<p><img class='c' src='%s'></p>" % e(c))
        r0 = rs[0]
        h.append("<p>%d triangles, %d×%d, %d view(s); reference: %s.<br><img class='t' src='%s' title='reference'></p>"
                 % (r0["triangles"], r0["width"], r0["height"], r0["views"], e(r0["reference"]), e(r0.get("reference_image", ""))))
        h.append("<table><tr><th>method</th><th>ms median</th><th>min–max</th><th>passes</th><th>RMSE</th><th>PSNR dB</th>"
                 "<th>SSIM</th><th>max abs</th><th>&gt;1/255</th><th>Mfrag/s</th><th>of bound</th><th>llvmpipe ÷</th>"
                 "<th>C++ ÷</th><th>device MB</th><th>image</th><th>error</th></tr>")
        for r in rs:
            dev = r["device_bytes"]
            h.append("<tr><td>%s</td><td>%s</td><td>%s–%s</td><td>%d</td><td>%s</td><td>%.1f</td><td>%.4f</td><td>%s</td>"
                     "<td>%.2f%%</td><td>%.0f</td><td>%.1f%%</td><td>%s</td><td>%s</td><td>%s</td>"
                     "<td><img class='t' src='%s'></td><td><img class='t' src='%s'></td></tr>"
                     % (e(r["label"]), fmt(r["ms"]["median"]), fmt(r["ms"]["min"]), fmt(r["ms"]["max"]), r["passes"],
                        fmt(r["error"]["rmse"]), r["error"]["psnr_db"], r["error"]["ssim"], fmt(r["error"]["max_abs"]),
                        100 * r["error"]["over_1_255"], r["fragments_per_second"] / 1e6, 100 * r["fraction_of_bound"],
                        fmt(r["llvmpipe_over_this"], "%.2f×"), fmt(r["cpu_exact_over_this"], "%.2f×"),
                        fmt(dev / 1e6 if dev is not None else None, "%.1f"), e(r["image"]), e(r["heat_map"])))
        h.append("</table>")
    h.append("<h2>Every run</h2><p><a href='results.csv'>results.csv</a>, <a href='stages.csv'>stages.csv</a>, "
             "<a href='results.json'>results.json</a></p></body></html>")
    with open(os.path.join(out, "index.html"), "w") as f:
        f.write("\n".join(h) + "\n")
    print("charts.py: %d charts, index.html and headline.md in %s%s" % (len(charts) + sum(len(v) for v in per_scene.values()), out,
                                                                     "; " + doc if doc else ""))


if __name__ == "__main__":
    main()
