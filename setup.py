"""Ships the committed ``models/`` and ``configs/`` inside the wheel, as
``drake_tactile/_data/{models,configs}``, where ``drake_tactile.resources`` finds them
after a non-editable ``pip install .`` (an editable install reads the checkout's folders).
Everything else about the package is in pyproject.toml."""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
DATA_FOLDERS = ("models", "configs")


class BuildPyWithData(build_py):
    """build_py that also copies the data folders into the built package."""

    def run(self):
        super().run()
        if self.editable_mode:
            return
        for name in DATA_FOLDERS:
            shutil.copytree(
                ROOT / name,
                Path(self.build_lib) / "drake_tactile" / "_data" / name,
                dirs_exist_ok=True,
                ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".*"),
            )


setup(cmdclass={"build_py": BuildPyWithData})
