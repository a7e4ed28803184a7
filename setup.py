"""Only the package list, which pyproject.toml cannot state: every package found under sim_core/
and cockpit/ (a new subpackage ships without an edit here), plus the two data-only packages that
pyproject.toml's package-dir maps onto the top-level assets/ and web/ (discovery cannot see them)."""

from setuptools import find_packages, setup

setup(packages=find_packages(include=["sim_core", "sim_core.*", "cockpit", "cockpit.*"])
      + ["sim_core.assets", "cockpit.web"])
