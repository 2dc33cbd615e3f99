"""table3.py: the paired comparison of two systems' trials, view by view, with known answers."""
import json
import os
import tempfile
import unittest

import table3


def rate(s, n):
    return {"rate": s / n, "ci95": [0.0, 1.0], "successes": s, "trials": n}


def report(systems, objects=("box",)):
    """A report.json of `systems`: {key: [success of view 0, 1, ...]}, every view of object 'box'."""
    rows, results = [], []
    for key, outcomes in systems.items():
        s, n = sum(outcomes), len(outcomes)
        rows.append({"key": key, "system": key, "total": rate(s, n), "per_object": {"box": rate(s, n)}})
        proposal, refine = key.split(" + ")
        for i, ok in enumerate(outcomes):
            results.append({"id": f"view_{i}", "object": "box", "proposal": proposal, "refine": refine, "success": ok})
    return {"table3": {"objects": list(objects), "rows": rows}, "results": results}


class PairedTest(unittest.TestCase):
    def test_sign_test(self):
        self.assertEqual(table3.sign_test_p(0, 0), 1.0)
        self.assertAlmostEqual(table3.sign_test_p(14, 1), 32 / 2 ** 15)  # 2 * (1 + 15) / 2^15
        self.assertAlmostEqual(table3.sign_test_p(1, 14), table3.sign_test_p(14, 1))
        self.assertEqual(table3.sign_test_p(3, 3), 1.0)

    def test_views_only_one_system_lifted_across_reports(self):
        with tempfile.TemporaryDirectory() as d:
            a = os.path.join(d, "a.json")
            b = os.path.join(d, "b.json")
            with open(a, "w") as f:
                json.dump(report({"gpnet + none": [True, False, False, True, True]}), f)
            with open(b, "w") as f:
                json.dump(report({"gpnet + visible": [True, True, True, False, True]}), f)
            rows, objects, trials = table3.load([a, b])
        self.assertEqual(table3.paired(trials, "gpnet + visible", "gpnet + none"), (5, 2, 1))
        lines = table3.orderings(rows, objects, trials)
        first = lines[0]
        self.assertTrue(first.startswith("- holds: GPNet + None < GPNet + Visible"), first)
        self.assertIn("paired on 5 views: gpnet + visible alone lifts 2, gpnet + none alone 1, sign test p = 1", first)
        # Without per-view results, no paired figure.
        self.assertNotIn("paired", table3.orderings(rows, objects, {})[0])


if __name__ == "__main__":
    unittest.main()
