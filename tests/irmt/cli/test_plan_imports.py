"""``irmt plan`` on a built-in arm imports only the modules it needs."""

from __future__ import annotations


def test_plan_on_a_builtin_arm_imports_only_what_it_needs(tmp_path):
    """Start-up (benchmarks/startup.py times it): a built-in arm's URDF is read without
    yourdfpy / trimesh, toppra comes without matplotlib, the IK without qpsolvers."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from irmt.cli import run\n"
        f"rc = run(['plan', '--robot', 'panda', '--command', 'pull open drawer', '--out', {str(tmp_path)!r}])\n"
        "heavy = ('yourdfpy', 'trimesh', 'matplotlib', 'qpsolvers', 'torch', 'meshcat')\n"
        "print(rc, sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "0 []", out.stdout[-500:]
