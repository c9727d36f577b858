"""viscogym against an independent simulator of the same flagellum: PyElastica's explicit Cosserat
rod (viscogym.bench.peer), given the same length, stiffness, mass, drag and curvature wave.

The two discretise differently (beads and bonds against elements with shear and rotational
inertia; implicit overdamped against explicit inertial), so they agree to the discretisation of
each, not to the bit: at N = 10 their Omega1 and speed differ by 0.4 % and 0.1 % over 3 beats
(`viscogym bench peer --quick`; the rod's inertia and its end treatment), after a first beat in
which they differ more (2.5 %: an inertial rod's start from rest), so the rates are taken after it. The test allows 2 %; a wrong drag tensor, a wave
travelling the other way or a bending rigidity off by a factor would be far outside."""
import pytest

from viscogym.bench.peer import run_pyelastica, run_viscogym


def test_omega1_and_speed_agree_with_pyelastica():
    ours = run_viscogym(10, 3, 1)
    peer = run_pyelastica(10, 3, 1)
    assert ours["omega1"] == pytest.approx(peer["omega1"], rel=0.02)
    assert ours["speed"] == pytest.approx(peer["speed"], rel=0.02)
    assert ours["omega1"] > 0.01       # a real rotation toward the gradient, not two zeros that agree
