#!/usr/bin/env python3
"""bench/charts.py's charts read without the docs: checked from the figures themselves
(matplotlib's Agg backend, text boxes from get_window_extent) on tests/data/charts/results.json,
a fixture shaped like the quick suite with its most crowded scene.

  python3 tests/charts_test.py        (CTest: strata_charts)
  STRATA_CHARTS_RESULTS=bench-quick python3 tests/charts_test.py   also checks a real suite's charts
"""
import importlib.util
import itertools
import json
import os
import shutil
import sys
import tempfile
import unittest

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "data", "charts", "results.json")
spec = importlib.util.spec_from_file_location("charts", os.path.join(HERE, "..", "bench", "charts.py"))
charts = importlib.util.module_from_spec(spec)
spec.loader.exec_module(charts)

CROWDED = "quads-64-4000@1024x768"


def load_runs():
    with open(FIXTURE) as f:
        return json.load(f)["runs"]


def scene_runs(runs, key):
    return [r for r in runs if r["group"] == "methods" and r["scene_key"] == key]


def box(artist, renderer):
    """The text's own box (an Annotation's get_window_extent also spans its leader line)."""
    if isinstance(artist, matplotlib.text.Annotation):
        b = matplotlib.text.Text.get_window_extent(artist, renderer)
    else:
        b = artist.get_window_extent(renderer)
    return (b.x0, b.y0, b.x1, b.y1)


def overlap(a, b):
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def all_texts(fig):
    return [t for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text().strip()]


def titles(fig):
    out = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    return out + [ax.get_title() for ax in fig.axes if ax.get_title()]


class ParetoChart(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.runs = scene_runs(load_runs(), CROWDED)
        cls.fig = charts.make_pareto_figure(CROWDED, cls.runs)
        cls.fig.canvas.draw()
        cls.renderer = cls.fig.canvas.get_renderer()
        cls.labels = [t for t in all_texts(cls.fig) if t.get_gid() == "point-label"]

    @classmethod
    def tearDownClass(cls):
        plt.close(cls.fig)

    def test_title_in_words(self):
        t = " ".join(titles(self.fig))
        self.assertNotIn("@", t, "the title must not be the internal key")
        self.assertNotIn("quads-64", t)
        for words in ("64 large overlapping transparent quads", "4000 small triangles", "8,128 triangles",
                      "1024×768 pixels", "lower left is better"):
            self.assertIn(words, t)

    def test_axes_state_units(self):
        ax, band = self.fig.axes[0], self.fig.axes[1]
        self.assertIn("RMSE", ax.get_ylabel())
        self.assertIn("linear premultiplied RGBA, 0–1 = black–white", ax.get_ylabel())
        self.assertIn("frame time in ms", band.get_xlabel())

    def test_exact_runs_in_their_own_band(self):
        ax, band = self.fig.axes[0], self.fig.axes[1]
        self.assertIn("exact", band.get_ylabel())
        exact = {r["label"] for r in self.runs if r["error"]["rmse"] == 0}
        self.assertGreaterEqual(len(exact), 3)
        in_band = {t.get_text() for t in band.texts if t.get_gid() == "point-label"}
        in_main = {t.get_text() for t in ax.texts if t.get_gid() == "point-label"}
        self.assertEqual(exact, in_band, "every exact run, and only those, is labelled in the band")
        self.assertFalse(exact & in_main)
        # no fake floor: the log axis stops near the smallest real error, not at 1e-7
        smallest = min(r["error"]["rmse"] for r in self.runs if r["error"]["rmse"] > 0)
        self.assertGreater(ax.get_ylim()[0], smallest / 20)
        self.assertNotIn("1e-07", " ".join(t.get_text() for t in all_texts(self.fig)))

    def test_legend_names_every_family_and_the_frontier(self):
        legends = [lg for ax in self.fig.axes for lg in [ax.get_legend()] if lg is not None]
        self.assertEqual(len(legends), 1)
        entries = [t.get_text() for t in legends[0].get_texts()]
        for m in {r["method"] for r in self.runs}:
            self.assertIn(charts.FAMILY_WORDS[m], entries)
        self.assertTrue(any("Pareto frontier" in e for e in entries))
        # each family's legend marker has the family's colour
        for handle, text in zip(legends[0].legend_handles if hasattr(legends[0], "legend_handles")
                                else legends[0].legendHandles, entries):
            for m, words in charts.FAMILY_WORDS.items():
                if words == text:
                    self.assertEqual(to_hex(handle.get_color()), charts.FAMILY_STYLE[m][0], m)

    def test_every_run_labelled_once_without_overlaps(self):
        texts = [t.get_text() for t in self.labels]
        listed = [t for t in all_texts(self.fig) if t.get_gid() == "unplaced-labels"]
        listed_text = listed[0].get_text() if listed else ""
        for r in self.runs:
            n = texts.count(r["label"])
            self.assertTrue(n == 1 or (n == 0 and (r["label"] + ":") in listed_text), r["label"])
        self.assertGreaterEqual(len(self.labels), len(self.runs) - 3, "most labels sit on the chart")
        boxes = [(t.get_text(), box(t, self.renderer)) for t in self.labels]
        for (na, a), (nb, b) in itertools.combinations(boxes, 2):
            self.assertFalse(overlap(a, b), "labels '%s' and '%s' overlap" % (na, nb))
        # nor do they cover the title, the legend, the axis labels or the caption
        others = [t for t in all_texts(self.fig) if t.get_gid() != "point-label"]
        for t in self.labels:
            for o in others:
                if o.get_text() in ("← faster    ↓ more accurate",):
                    continue
                self.assertFalse(overlap(box(t, self.renderer), box(o, self.renderer)),
                                 "label '%s' covers '%s'" % (t.get_text(), o.get_text()[:40]))
        # and stay inside their axes
        for t in self.labels:
            a, frame = box(t, self.renderer), box(t.axes, self.renderer)
            self.assertTrue(a[0] >= frame[0] and a[2] <= frame[2] and a[1] >= frame[1] and a[3] <= frame[3],
                            t.get_text())

    def test_caption_explains_the_frontier(self):
        caption = [t.get_text() for t in all_texts(self.fig) if t.get_gid() == "caption"]
        self.assertEqual(len(caption), 1)
        c = " ".join(caption[0].split())
        self.assertIn("Pareto frontier", c)
        self.assertIn("no other strata method beats in both time and error", c)
        self.assertIn("Lower left is better", c)
        self.assertIn("linear premultiplied RGBA, 0–1 = black–white", c)
        # the caption fits in the figure
        fb = self.fig.bbox
        cb = box([t for t in all_texts(self.fig) if t.get_gid() == "caption"][0], self.renderer)
        self.assertTrue(cb[0] >= fb.x0 and cb[2] <= fb.x1 and cb[1] >= fb.y0, cb)


class EveryChart(unittest.TestCase):
    def test_colours_kept_across_charts(self):
        runs = load_runs()
        fig = charts.make_params_figure(CROWDED, scene_runs(runs, CROWDED))
        lines = {t.get_text(): h for ax in fig.axes if ax.get_legend()
                 for t, h in zip(ax.get_legend().get_texts(), ax.get_legend().legend_handles
                                 if hasattr(ax.get_legend(), "legend_handles") else ax.get_legend().legendHandles)}
        for m in ("peel", "kbuffer", "dual-peel"):
            self.assertEqual(to_hex(lines[charts.FAMILY_WORDS[m]].get_color()), charts.FAMILY_STYLE[m][0], m)
        plt.close(fig)
        fig, _ = charts.make_scaling_figure(runs, "resolution", lambda r: r["width"] * r["height"], "pixels")
        for line in fig.axes[0].get_lines():
            label = line.get_label()
            for m in ("abuffer", "peel", "cpu-exact"):
                if label.startswith(m + " "):
                    self.assertEqual(to_hex(line.get_color()), charts.FAMILY_STYLE[m][0], label)
        plt.close(fig)

    def test_script_writes_readable_charts(self):
        self.check_script(FIXTURE, ("pareto-quads-64-4000-1024x768.png", "pareto-quads-64-0-1024x768.png",
                                    "params-quads-64-4000-1024x768.png", "scaling-resolution.png",
                                    "envmap-resolution.png"))

    @unittest.skipUnless(os.environ.get("STRATA_CHARTS_RESULTS"), "STRATA_CHARTS_RESULTS=DIR of a real suite's results")
    def test_real_results(self):
        self.check_script(os.path.join(os.environ["STRATA_CHARTS_RESULTS"], "results.json"), ())

    def check_script(self, results, expected):
        out = tempfile.mkdtemp(prefix="strata-charts-test-")
        try:
            shutil.copy(results, os.path.join(out, "results.json"))
            figures = []
            real_savefig = matplotlib.figure.Figure.savefig

            def spy(fig, path, *args, **kwargs):  # every chart the script saves, checked before it is closed
                fig.canvas.draw()
                r = fig.canvas.get_renderer()
                t = " ".join(titles(fig))
                figures.append(os.path.basename(path))
                self.assertTrue(t, path)
                self.assertNotIn("@", t, path)
                self.assertTrue(any(ax.get_legend() for ax in fig.axes), "%s has no legend" % path)
                for ax in fig.axes:
                    if ax.axison and ax.get_lines():
                        self.assertTrue(ax.get_ylabel() and (ax.get_xlabel() or ax.get_shared_x_axes()), path)
                # the texts a reader reads: point labels, titles, captions, legends (not tick labels,
                # which matplotlib also keeps for ticks outside the view)
                texts = [x for x in all_texts(fig) if x.get_gid() in ("point-label", "caption")]
                texts += [ax.title for ax in fig.axes if ax.get_title()]
                texts += [fig._suptitle] if fig._suptitle is not None else []
                texts += [t for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
                for a, b in itertools.combinations(texts, 2):
                    self.assertFalse(overlap(box(a, r), box(b, r)),
                                     "%s: '%s' and '%s' overlap" % (path, a.get_text()[:30], b.get_text()[:30]))
                return real_savefig(fig, path, *args, **kwargs)

            matplotlib.figure.Figure.savefig = spy
            try:
                argv = sys.argv
                sys.argv = ["charts.py", out]
                charts.main()
            finally:
                sys.argv = argv
                matplotlib.figure.Figure.savefig = real_savefig
            self.assertTrue(figures, "no chart written")
            for name in expected:
                self.assertIn(name, figures)
                self.assertGreater(os.path.getsize(os.path.join(out, name)), 10000, name)
            self.assertTrue(os.path.exists(os.path.join(out, "index.html")))
            if os.environ.get("STRATA_CHARTS_KEEP"):
                print("charts kept in", out)
                out = None
        finally:
            if out:
                shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
