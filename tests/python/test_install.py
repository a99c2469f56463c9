"""cmake --install puts the package where Debian's python3 looks, and the installed package
imports and finds plugins (staged under DESTDIR, they are the build tree's: the configured
prefix's plugin folder is not there)."""

import os
import site
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def install():
    if "PREFMARL_INSTALL" not in os.environ:
        pytest.fail("PREFMARL_INSTALL is not set: run the Python tests through ctest")
    cmake, build, package_dir, library_dir = os.environ["PREFMARL_INSTALL"].split("|")
    return cmake, build, package_dir, library_dir


def test_the_package_goes_where_python_looks(install):
    _, _, package_dir, _ = install
    if not package_dir.startswith(("/usr/local/", "/usr/lib/")):
        pytest.skip(f"the install prefix of {package_dir} is not one python3 looks in: PYTHONPATH must name it")
    assert package_dir in site.getsitepackages()


def test_the_installed_package_imports_and_finds_plugins(install, tmp_path):
    cmake, build, package_dir, library_dir = install
    done = subprocess.run([cmake, "--install", build], env=dict(os.environ, DESTDIR=str(tmp_path)),
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    staged = str(tmp_path) + package_dir
    assert os.path.exists(os.path.join(staged, "prefmarl", "__init__.py"))
    assert os.path.exists(os.path.join(staged, "prefmarl", "parallel.py"))
    env = dict(os.environ, PYTHONPATH=staged, LD_LIBRARY_PATH=str(tmp_path) + library_dir)
    code = "import prefmarl; print(prefmarl._prefmarl.__file__); print(len(prefmarl.plugins()))"
    ran = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=str(tmp_path))
    assert ran.returncode == 0, ran.stderr
    module_file, count = ran.stdout.split()
    assert module_file.startswith(staged)
    assert int(count) > 0
