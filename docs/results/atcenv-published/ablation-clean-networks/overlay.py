#!/usr/bin/python3
"""The ablation's two arms on one figure: rel-fnn-s1 with the published networks (critics
trained on environment-unit actions) and with clean ones, 100-episode rolling means.
Run from the repository root: /usr/bin/python3 docs/results/atcenv-published/ablation-clean-networks/overlay.py
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(os.path.dirname(HERE)))
from overlay import overlay  # noqa: E402  (docs/results/overlay.py)

overlay([("atcenv networks (critics in environment units)", os.path.join(HERE, "..", "runs", "rel-fnn-s1"), None, 1.5),
         ("clean networks", os.path.join(HERE, "runs", "rel-fnn-s1"), None, 1.5)],
        "rel-fnn, atcenv profile, sac_value, seed 1: the critics' action units, one seed per arm",
        os.path.join(HERE, "overlay.png"))
