#!/usr/bin/env python3
"""strata-bench's charts and report: reads DIR/results.json and writes into DIR

  pareto-<scene>.png      error against frame time, every method and parameter a point, the
                          Pareto frontier drawn (one chart per scene of the "methods" group)
  params-<scene>.png      error against layers / K (peel, dual-peel, kbuffer) and per stipple pattern
  scaling-resolution.png  time against pixels, log-log, fitted slope per method in the legend
  scaling-triangles.png   time against triangles
  scaling-depth.png       time against mean depth complexity
  envmap-resolution.png   reflection error against the environment map's size, per parameterization
  object-size.png         reflection error against the reflective object's scale
  headline.md             the headline ratios as a Markdown table (the README's benchmark table)
  index.html              the static report: headline table, charts, per scene each method's image
                          beside its error heat map

Usage: python3 bench/charts.py DIR      (strata-bench runs it after a suite and after a merge)
"""
import html
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Errors of exactly 0 are drawn at this floor on log axes (and marked "exact").
ERROR_FLOOR = 1e-7
HEADLINE_SCENES = ["quads-64-0@1024x768", "quads-64-4000@1024x768"]
# The heat maps' full scale (bench/strata_bench.cpp, kHeatFullScale).
HEAT_FULL_SCALE = 0.25


def slug(s):
    return re.sub(r"[^A-Za-z0-9]", "-", s)


def is_baseline(r):
    return r["method"] in ("llvmpipe-peel", "cpu-exact")


def floor_err(v):
    return max(v, ERROR_FLOOR)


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


def chart_pareto(out, scene, runs):
    fig, ax = plt.subplots(figsize=(9, 6))
    pts = []
    for r in runs:
        t, e = r["ms"]["median"], floor_err(r["error"]["rmse"])
        pts.append((t, e, r))
        style = dict(marker="s", color="black") if is_baseline(r) else dict(marker="o")
        ax.errorbar([t], [e], xerr=[[t - r["ms"]["min"]], [r["ms"]["max"] - t]], linestyle="none", capsize=2,
                    markersize=6, **style)
        ax.annotate(r["label"] + (" (exact)" if r["error"]["rmse"] == 0 else ""), (t, e), textcoords="offset points",
                    xytext=(4, 3), fontsize=7)
    front = pareto([p for p in pts if not is_baseline(p[2])])
    if front:
        xs, ys = [front[0][0]], [front[0][1]]
        for p in front[1:]:
            xs += [p[0], p[0]]
            ys += [ys[-1], p[1]]
        ax.plot(xs, ys, "-", color="tab:red", alpha=0.6, label="Pareto frontier (strata methods)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("frame time, median ms (bars: min–max)")
    ax.set_ylabel("RMSE against the reference (0 drawn at %g)" % ERROR_FLOOR)
    ax.set_title("%s: error against time (squares: baselines)" % scene)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    name = "pareto-%s.png" % slug(scene)
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return name


def chart_params(out, scene, runs):
    series = {}
    for r in runs:
        if r["method"] in ("peel", "dual-peel", "kbuffer") and r["params"]["tolerance"] == 0:
            n = r["params"]["layers"] if r["params"]["layers"] > 0 else r["layers"]
            series.setdefault(r["method"], []).append((n, floor_err(r["error"]["rmse"]), r["params"]["layers"] == 0))
    stipple = [(r["params"]["pattern"], floor_err(r["error"]["rmse"])) for r in runs if r["method"] == "stipple"]
    if not any(len(v) > 1 for v in series.values()) and len(stipple) < 2:
        return None
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    for m, pts in sorted(series.items()):
        pts.sort()
        a.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=m)
        for p in pts:
            if p[2]:
                a.annotate("until done", (p[0], p[1]), textcoords="offset points", xytext=(3, 3), fontsize=7)
    a.set_xscale("log", base=2)
    a.set_yscale("log")
    a.set_xlabel("layers (peel, dual-peel) or K (kbuffer)")
    a.set_ylabel("RMSE (0 drawn at %g)" % ERROR_FLOOR)
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    if stipple:
        b.bar([p[0] for p in stipple], [p[1] for p in stipple], color="tab:gray")
        b.set_yscale("log")
        b.set_title("stipple pattern", fontsize=9)
        b.set_ylabel("RMSE")
    else:
        b.axis("off")
    fig.suptitle("%s: error against layers / K / pattern" % scene)
    fig.tight_layout()
    name = "params-%s.png" % slug(scene)
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return name


def chart_scaling(out, runs, group, xkey, xlabel):
    rs = [r for r in runs if r["group"] == group]
    if not rs:
        return None, {}
    fig, ax = plt.subplots(figsize=(8, 5.5))
    slopes = {}
    by = {}
    for r in rs:
        by.setdefault(r["label"], []).append(r)
    for label, pts in sorted(by.items()):
        pts.sort(key=xkey)
        xs = [xkey(r) for r in pts]
        ys = [r["ms"]["median"] for r in pts]
        s = loglog_slope(xs, ys)
        slopes[label] = s
        ax.errorbar(xs, ys, yerr=[[r["ms"]["median"] - r["ms"]["min"] for r in pts],
                                  [r["ms"]["max"] - r["ms"]["median"] for r in pts]],
                    marker="s" if label.startswith(("llvmpipe", "cpu-exact")) else "o", capsize=2,
                    label="%s (slope %s)" % (label, "%.2f" % s if s is not None else "—"))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("frame time, median ms")
    ax.set_title("time against %s (log-log; slope of the least-squares line)" % xlabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    name = "scaling-%s.png" % group
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return name, slopes


def chart_reflection(out, runs, group, xkey, series_key, xlabel, name, logx):
    rs = [r for r in runs if r["group"] == group]
    if not rs:
        return None
    fig, ax = plt.subplots(figsize=(8, 5))
    by = {}
    for r in rs:
        by.setdefault(series_key(r), []).append(r)
    for k, pts in sorted(by.items()):
        pts.sort(key=xkey)
        ax.plot([xkey(r) for r in pts], [floor_err(r["error"]["rmse"]) for r in pts], "o-", label="%s, RMSE" % k)
        ax.plot([xkey(r) for r in pts], [max(r["error"]["over_1_255"], ERROR_FLOOR) for r in pts], "x--", alpha=0.6,
                label="%s, fraction of pixels > 1/255" % k)
    if logx:
        ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("error against the ray-traced reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(rs[0]["scene"] + ": " + xlabel)
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return name


def fmt(v, spec="%.3g"):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return spec % v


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
    for group, what in (("resolution", "pixels"), ("triangles", "triangles"), ("depth", "depth complexity")):
        s = slopes.get(group, {})
        if s:
            rows.append(("time against %s, log-log slope" % what, ", ".join(
                "%s %.2f" % (k, v) for k, v in sorted(s.items()) if v is not None), ""))
    return rows


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: charts.py RESULTS_DIR")
    out = sys.argv[1]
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
    print("charts.py: %d charts, index.html and headline.md in %s" % (len(charts) + sum(len(v) for v in per_scene.values()), out))


if __name__ == "__main__":
    main()
