"""`octolink sitl --vehicle FILE.toml`: the [vehicle] (nominal), [plant] (true) and [environment]
tables of the scenario schema. A true mass heavier than the nominal one is a model error the
estimator sees: EST_MASS (NAMED_VALUE_FLOAT, pymavlink over UDP) comes within 1 % of the true
mass. A bad file exits 2 naming the key and writes nothing (not even the data dir)."""

import subprocess

from conftest import OCTOLINK_BIN, mav

SPEED = 4.0
TRUE_MASS_KG = 1.65  # nominal: the quad-x preset's 1.5 kg


def test_vehicle_file_true_mass_shows_in_est_mass(sitl_factory, client_factory, tmp_path):
    f = tmp_path / "heavy.toml"
    f.write_text(f'[vehicle]\nairframe = "quad-x"\n[plant]\nmass_kg = {TRUE_MASS_KG}\n')
    s = sitl_factory("--vehicle", f, speed_factor=SPEED)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    c.param_set("OCT_EST_EN", 1, mav.MAV_PARAM_TYPE_INT32)
    c.arm_and_takeoff(expect_alt=2.5, tol=0.3)
    c.pump(5.0 / SPEED)
    m = c.recv("NAMED_VALUE_FLOAT", 2.0, cond=lambda m: m.name == "EST_MASS")
    print(f"--vehicle with [plant] mass_kg = {TRUE_MASS_KG} (nominal 1.5): EST_MASS {m.value:.4f} kg "
          f"({(m.value - TRUE_MASS_KG) / TRUE_MASS_KG * 100:+.2f} %)")
    assert abs(m.value - TRUE_MASS_KG) / TRUE_MASS_KG < 0.01, m.value


def test_bad_vehicle_file_exits_2_naming_the_key_and_writes_nothing(tmp_path):
    data = tmp_path / "data"
    for text, key in [("[plant]\nmass_kg = -1.0\n", "plant.mass_kg"),
                      ("[vehicle]\nairframe = \"quad-x\"\nmass = 2\n", "mass"),
                      ("[environment]\nground = false\n", "environment.ground")]:
        f = tmp_path / "bad.toml"
        f.write_text(text)
        r = subprocess.run([OCTOLINK_BIN, "sitl", "--vehicle", str(f), "--data-dir", str(data), "--duration", "1"],
                           capture_output=True, text=True, timeout=20)
        assert r.returncode == 2, (text, r.returncode, r.stderr)
        assert key in r.stderr and "bad.toml" in r.stderr, r.stderr
        assert not data.exists()
