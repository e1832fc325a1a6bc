from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(
    packages=["as_sim"], package_dir={"": "src"},
    entry_points={"console_scripts": ["as_sim_mil = as_sim.entry_points:mil",
                                       "as_sim_fig12 = as_sim.entry_points:fig12",
                                       "as_sim_study = as_sim.entry_points:study"]}))
