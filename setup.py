"""Build hook: the wheel carries the starter project (pipelines/, configs/, tasks/) as armstone/project/.

The folders stay at the top of the checkout, where a user of the source tree edits them; a wheel
installed elsewhere finds them in the package (armstone.pipeline.project). Everything else is in
pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

PROJECT_FOLDERS = ("pipelines", "configs", "tasks")


class BuildPyWithProject(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads them from the checkout
        root = Path(__file__).resolve().parent
        dest = Path(self.build_lib) / "armstone" / "project"
        for name in PROJECT_FOLDERS:
            shutil.copytree(root / name, dest / name, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


setup(cmdclass={"build_py": BuildPyWithProject})
