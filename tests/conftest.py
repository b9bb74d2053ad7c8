import os

# Offscreen rendering everywhere the tests run (CI has no display): Mesa's EGL.
os.environ.setdefault("MUJOCO_GL", "egl")


def load_script(name: str):
    """scripts/NAME.py as a module, with scripts/ on the path while it loads (the scripts
    import scripts/common.py)."""
    import importlib.util
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    sys.path.insert(0, str(script.parent))
    try:
        spec = importlib.util.spec_from_file_location(f"{name}_script", script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(script.parent))
    return module
