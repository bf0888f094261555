"""sim/bullet.py: pybullet's build-time banner is dropped at import; anything else written then is kept."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from sim.bullet import BANNER, quiet_import

TIMEOUT_S = 60


def _stderr_of(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT_S)
    assert out.returncode == 0, out.stderr
    return out.stderr


def test_pybullet_itself_prints_the_banner_and_sim_bullet_does_not() -> None:
    assert BANNER.decode() in _stderr_of("import pybullet")  # what there is to silence
    assert _stderr_of("from sim.bullet import p; import sys; assert 'pybullet' in sys.modules") == ""
    assert _stderr_of("import sim.pybullet_sim, sim.raycast") == ""


def test_other_output_during_the_import_still_reaches_stderr(tmp_path, monkeypatch, capfd) -> None:
    (tmp_path / "noisy_ext.py").write_text(textwrap.dedent("""
        import os
        os.write(2, b"pybullet build time: Jan  1 2000\\n")
        os.write(2, b"warning: something real\\n")
        VALUE = 42
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    module = quiet_import("noisy_ext")
    assert module.VALUE == 42
    err = capfd.readouterr().err
    assert err == "warning: something real\n"
    print("after", file=sys.stderr)  # descriptor 2 is back where it was
    assert capfd.readouterr().err == "after\n"
    sys.modules.pop("noisy_ext", None)


def test_a_failing_import_raises_and_its_output_is_kept(tmp_path, monkeypatch, capfd) -> None:
    (tmp_path / "broken_ext.py").write_text(
        "import os\nos.write(2, b'cannot load libfoo\\n')\nraise ImportError('libfoo')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ImportError, match="libfoo"):
        quiet_import("broken_ext")
    assert capfd.readouterr().err == "cannot load libfoo\n"
