from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(
    packages=["as_mil", "as_mil.study"], package_dir={"": "src"},
    entry_points={"console_scripts": ["devkit_mil = as_mil.entry_points:mil",
                                       "devkit_fig12 = as_mil.entry_points:fig12",
                                       "devkit_study = as_mil.entry_points:study",
                                       "devkit_calibrate = as_mil.entry_points:calibrate"]}))
