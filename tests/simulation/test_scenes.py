"""Scenes: validation (each error names the key, the value and the range), the shipped paper scene,
and the parameters a scene defines (simulation/model.py) against docs/conventions.md written out."""
from __future__ import annotations

import math
import tomllib

import pytest

from viscogym.physics.params import FIELD_KINDS
from viscogym.simulation.chain import chain_from_scene, verlet_dt_bound
from viscogym.simulation.model import field_from_scene
from viscogym.simulation.scene import SceneError, load_scene, scene_path, shipped_scenes, validate_scene
from viscogym.simulation.swimmers import Swimmers


def _error(**sections) -> str:
    with pytest.raises(SceneError) as err:
        validate_scene(sections)
    return str(err.value)


@pytest.mark.bad_input(
    'unknown scene key, value out of range',
    'scene file, `--set`, `overrides=`',
    '`SceneError`: key, value, allowed range',
    section='scenes')
@pytest.mark.bad_input(
    'a BDF order other than 2 or 3, or 3 with verlet',
    '`integrator.order`',
    '`SceneError` naming `integrator.order` and the allowed values',
    section='scenes')
def test_bad_scenes_name_key_and_range(tmp_path):
    msg = _error(flagellum={"beads": 2})
    assert "flagellum.beads" in msg and "2" in msg and ">= 3" in msg
    msg = _error(flagellum={"sp4": -5.0})
    assert "flagellum.sp4" in msg and "-5.0" in msg and "> 0" in msg
    msg = _error(flagellum={"stiffness": -1e-4})
    assert "flagellum.stiffness" in msg and "> 0" in msg
    msg = _error(flagellum={"bead": 50})
    assert "unknown key" in msg and "flagellum.bead" in msg
    msg = _error(colour={"red": 1})
    assert "unknown key" in msg and "colour" in msg
    for floor in (0.0, -0.2):
        msg = _error(field={"kind": "linear", "alpha": 0.5, "floor": floor})
        assert "field.floor" in msg and "> 0" in msg
    msg = _error(field={"kind": "comoving", "alpha": 2.5})
    assert "field.alpha" in msg
    msg = _error(run={"beats": 2, "transient": 2})
    assert "run.beats" in msg and "run.transient" in msg
    msg = _error(integrator={"order": 4})
    assert "integrator.order" in msg and "2 or 3" in msg
    msg = _error(integrator={"kind": "verlet", "order": 3})
    assert "integrator.order" in msg and "implicit" in msg
    # through a scene file and through --set style overrides
    bad = tmp_path / "bad.toml"
    bad.write_text("[flagellum]\nbeads = 1\n")
    with pytest.raises(SceneError, match="flagellum.beads"):
        load_scene(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("[flagellum\n")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(broken)
    with pytest.raises(SceneError, match="flagellum.sp4"):
        load_scene("paper-symmetric", ["flagellum.sp4=-1"])
    with pytest.raises(SceneError, match="section.key"):
        load_scene("paper-symmetric", ["beads=3"])
    with pytest.raises(SceneError, match="no such file"):
        load_scene("no-such-scene")



@pytest.mark.bad_input(
    'an unknown key that looks like a known one (`flagellum.b\u0435ads` with a Cyrillic e, `env.extra`)',
    'scene file, `--set`, `overrides=`',
    '`SceneError`: the key with non-ASCII letters escaped, the nearest allowed name and every allowed key '
    'of its section',
    section='scenes')
def test_an_unknown_key_names_the_allowed_keys_and_shows_a_look_alike():
    msg = _error(flagellum={"b\u0435ads": 30})
    assert "unknown key 'flagellum.b\\u0435ads'" in msg and "non-ASCII" in msg and "did you mean 'beads'" in msg
    assert "allowed in [flagellum]: beads, amplitude, wavelength" in msg
    msg = _error(env={"extra": 1})
    assert "unknown key 'env.extra' = 1" in msg and "allowed in [env]: c0_max, max_beats" in msg
    msg = _error(colour={"red": 1})
    assert "allowed in a scene: description, flagellum, field" in msg
    msg = _error(**{f"section{i}": {} for i in range(60000)})
    assert len(msg) < 1000 and msg.endswith("; and 59997 more errors")


@pytest.mark.bad_input(
    'a key read only by another kind: `field.grid_file` with a field that is not a grid, `model.rates` with '
    'the bead chain',
    'scene file, `--set`, `overrides=`',
    '`SceneError` naming the key and the kind it needs (the file used to be ignored without a word)',
    section='scenes')
def test_a_file_key_that_the_scene_would_never_read_is_refused():
    msg = _error(field={"kind": "exponential", "alpha": 0.4, "grid_file": "g.npy"})
    assert "field.grid_file = 'g.npy': read only by a grid field" in msg and "'exponential'" in msg
    msg = _error(model={"rates": "r.json"})
    assert "model.rates = 'r.json': read only by the orientation model" in msg and "'bead-chain'" in msg
    validate_scene({"model": {"kind": "spp", "rates": "r.json"}})       # read later, when the swimmers are built


@pytest.mark.bad_input(
    'a scene file that starts with a UTF-8 byte-order mark',
    '`load_scene`, `viscogym measure SCENE`',
    'read as without it',
    section='scenes')
def test_a_byte_order_mark_is_read_as_nothing(tmp_path):
    plain = scene_path("viscotaxis").read_bytes()
    marked = tmp_path / "bom.toml"
    marked.write_bytes(b"\xef\xbb\xbf" + plain)
    assert load_scene(marked) == load_scene("viscotaxis")


def test_overrides_are_toml_values():
    scene = load_scene("paper-symmetric", ["flagellum.beads=21", "field.kind=\"linear\"", "run.beats=5",
                                           "flagellum.c0=-0.25"])
    assert scene.flagellum.beads == 21 and scene.field.kind == "linear" and scene.run.beats == 5
    assert scene.flagellum.c0 == -0.25
    assert load_scene("paper-symmetric", {"field.alpha": 0.1}).field.alpha == 0.1


def test_shipped_scene_is_the_paper():
    with open(scene_path("paper-symmetric"), "rb") as fh:
        raw = tomllib.load(fh)
    s = validate_scene(raw)
    f = s.flagellum
    assert (f.beads, f.amplitude, f.wavelength, f.c0, f.sp4, f.friction_ratio) == (50, 6.28, 1.0, 0.0, 100.0, 1.81)
    assert (s.field.kind, s.field.alpha) == ("comoving", 0.4)
    assert s.field.direction == pytest.approx(math.pi / 2)
    assert {"paper-symmetric", "viscotaxis", "viscotaxis-paper", "viscotaxis-random-gradient"} <= set(shipped_scenes())
    for name in shipped_scenes():
        load_scene(name)                                    # every shipped scene validates


@pytest.mark.parametrize("over", [{}, {"flagellum.beads": 17, "flagellum.sp4": 1e3, "flagellum.friction_ratio": 2.0,
                                       "flagellum.wavelength": 0.5, "flagellum.amplitude": 3.0,
                                       "flagellum.mass": 2e-4, "flagellum.stiffness": 1e-3}])
def test_chain_follows_the_conventions(over):
    """docs/conventions.md: b = 1/(N-1), omega = 2 pi, q = 2 pi / lambda, kappa = 2 pi / Sp^4,
    k = kappa / (stiffness b^2), per-bead friction xi_perp b and xi_perp b / ratio, m = mass b."""
    scene = load_scene("paper-symmetric", over)
    f = scene.flagellum
    c = chain_from_scene(scene)
    b = 1.0 / (f.beads - 1)
    kappa = 2 * math.pi / f.sp4
    assert c.n == f.beads
    assert c.b == pytest.approx(b, rel=1e-15)
    assert c.omega == pytest.approx(2 * math.pi, rel=1e-15)
    assert c.q == pytest.approx(2 * math.pi / f.wavelength, rel=1e-15)
    assert c.ac == f.amplitude
    assert c.kappa == pytest.approx(kappa, rel=1e-15)
    assert c.kb3 == pytest.approx(kappa / b**3, rel=1e-14)
    assert c.k == pytest.approx(kappa / (f.stiffness * b * b), rel=1e-14)
    assert c.xi_perp == pytest.approx(b, rel=1e-15)
    assert c.xi_par == pytest.approx(b / f.friction_ratio, rel=1e-15)
    assert c.mass == pytest.approx(f.mass * b, rel=1e-15)


def test_chain_in_other_units():
    """The same flagellum at omega, kappa and friction scaled: Sp^4 = L^4 xi_perp omega / kappa is kept
    when kappa follows omega xi, and the bond spring follows kappa."""
    scene = load_scene("paper-symmetric")
    c = chain_from_scene(scene, omega=3.0, kappa=0.5, xi_scale=4.0)
    b = 1.0 / 49
    assert (c.omega, c.kappa) == (3.0, 0.5)
    assert c.xi_perp == pytest.approx(4.0 * b) and c.xi_par == pytest.approx(4.0 * b / 1.81)
    assert c.k == pytest.approx(0.5 / (3.18e-4 * b * b))


@pytest.mark.parametrize("kind", ["uniform", "comoving", "linear", "exponential"])
def test_field_from_scene(kind):
    scene = load_scene("paper-symmetric", {"field.kind": kind, "field.alpha": 0.3, "field.direction": -2.0,
                                           "field.floor": 0.2})
    fld = field_from_scene(scene, 3)
    assert fld.kind == FIELD_KINDS[kind] and fld.params.shape == (3,)
    assert all(fld.params["alpha"] == 0.3) and all(fld.params["floor"] == 0.2)
    assert fld.params["dx"] == pytest.approx([math.cos(-2.0)] * 3, abs=1e-15)
    assert fld.params["dy"] == pytest.approx([math.sin(-2.0)] * 3, abs=1e-15)


@pytest.mark.bad_input(
    'the verlet step above its stability bound',
    '`integrator.steps_per_beat`',
    '`SceneError` naming the bound and the smallest allowed steps per beat',
    section='scenes')
@pytest.mark.parametrize("n", [12, 30, 50])
def test_verlet_step_above_stability_bound_is_refused(n):
    """dt <= 1 / omega_max, omega_max^2 = (4 k + 16 kappa / b^3) / m (docs/numerics.md): a
    steps_per_beat below ceil(1 / bound) is refused naming the bound, k and m; at the bound accepted."""
    scene = load_scene("paper-symmetric", {"integrator.kind": "verlet", "flagellum.beads": n,
                                           "run.samples_per_beat": 4})
    b = 1.0 / (n - 1)
    kappa = 2 * math.pi / 100.0
    k = kappa / (3.18e-4 * b * b)
    m = 1e-3 * b                                        # m / (xi_perp b) = 1e-3 tau, xi_perp = 1 per L
    bound = math.sqrt(m / (4 * k + 16 * kappa / b**3))
    assert verlet_dt_bound(chain_from_scene(scene)) == pytest.approx(bound, rel=1e-14)
    minimum = math.ceil(1.0 / bound)
    with pytest.raises(SceneError) as err:
        Swimmers(scene.with_overrides({"integrator.steps_per_beat": minimum - 1}))
    msg = str(err.value)
    assert "integrator.steps_per_beat" in msg and "stability bound" in msg and f">= {minimum}" in msg
    assert f"k = {k:.4g}" in msg and f"m = {m:.3g}" in msg
    sw = Swimmers(scene.with_overrides({"integrator.steps_per_beat": minimum}))   # at the bound: accepted
    assert sw.steps_per_beat == 4 * math.ceil(minimum / 4)                       # a multiple of the samples
    assert Swimmers(scene).steps_per_beat == 4 * math.ceil(2 * minimum / 4)      # default: twice the minimum


def test_implicit_steps_per_beat_default_and_rounding():
    scene = load_scene("paper-symmetric", {"integrator.kind": "implicit"})       # N = 50
    assert scene.integrator.order is None and scene.bdf_order == 3     # BDF3 by default
    assert Swimmers(scene).steps_per_beat == 96
    assert Swimmers(scene.with_overrides({"integrator.order": 2})).steps_per_beat == 128
    assert Swimmers(scene.with_overrides({"integrator.steps_per_beat": 100})).steps_per_beat == 128
    assert Swimmers(scene.with_overrides({"integrator.steps_per_beat": 129})).steps_per_beat == 160
    assert load_scene("paper-symmetric").bdf_order == 2                # verlet: its own order


def test_the_default_order_follows_the_lowest_sp4_of_the_scene():
    """Unset, the order is BDF3 where Sp^4 eta / eta0 >= 1 wherever a run can go, else BDF2; an
    explicit 3 is refused below 0.1 (BDF3 turns erratic there: docs/numerics.md)."""
    from viscogym.simulation.scene import BDF3_DEFAULT_SP4, BDF3_MIN_SP4

    uniform = {"field.kind": "uniform", "integrator.kind": "implicit"}
    assert load_scene("paper-symmetric", {**uniform, "flagellum.sp4": BDF3_DEFAULT_SP4}).bdf_order == 3
    low = load_scene("paper-symmetric", {**uniform, "flagellum.sp4": 0.5})
    assert low.lowest_sp4() == 0.5 and low.bdf_order == 2
    assert load_scene("paper-symmetric", {**uniform, "flagellum.sp4": 0.5, "integrator.order": 3}).bdf_order == 3
    with pytest.raises(SceneError) as err:
        load_scene("paper-symmetric", {**uniform, "flagellum.sp4": 0.5 * BDF3_MIN_SP4, "integrator.order": 3})
    assert "integrator.order = 3" in str(err.value) and "0.1" in str(err.value)
    # comoving alpha: eta = 1 - |alpha| / 2 at the body's end; linear: its floor; exponential: its reach or env.min_eta
    assert load_scene("viscotaxis-paper").lowest_sp4() == pytest.approx(100 * (1 - 0.2))
    assert load_scene("viscotaxis").lowest_sp4() == pytest.approx(100 * 0.05 * math.exp(-0.2))
    assert load_scene("viscotaxis", {"env.min_eta": None}).bdf_order == 2      # 200 beats down: Sp^4 ~ 1e-4
