from __future__ import annotations

import numpy as np

from bridgeinspect.detector.matching import tally


def test_tally_counts_found_missed_and_made_up() -> None:
    gt = [(np.array([[0, 0, 10, 10], [20, 20, 30, 30], [50, 50, 60, 60]], float), np.array([6, 6, 1])),
          (np.zeros((0, 4)), np.zeros(0, int))]
    det = [(np.array([[1, 0, 11, 10], [0, 0, 10, 10], [80, 80, 90, 90], [50, 50, 60, 60]], float),
            np.array([6, 6, 6, 2]), np.array([0.9, 0.8, 0.7, 0.9])),
           (np.array([[0, 0, 5, 5]], float), np.array([1]), np.array([0.5]))]
    t = tally(gt, det)
    # Bolts (6): two labelled, three detected; the best-scored one matches the first box, the duplicate of it
    # and the stray one are false positives; the second labelled bolt is missed.
    assert t[6].as_dict() | {} == {"ground_truth": 2, "detections": 3, "true_positives": 1, "false_positives": 2,
                                   "missed": 1, "precision": round(1 / 3, 4), "recall": 0.5}
    assert (t[1].ground_truth, t[1].true_positives, t[1].false_positives) == (1, 0, 1)  # confused as class 2
    assert (t[2].ground_truth, t[2].false_positives) == (0, 1)
