from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(
    packages=["devkit_analysis"], package_dir={"": "src"},
    entry_points={"console_scripts": ["analyze_bags = devkit_analysis.entry_points:analyze_bags"]}))
