from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(
    packages=["as_mil"], package_dir={"": "src"},
    entry_points={"console_scripts": ["as_mil_calibrate = as_mil.entry_points:calibrate"]}))
