"""
Setup script for the drone_risk_ros ament_python package.

Works both under colcon (ROS workspace) and with plain ``pip install .``.
"""

from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'drone_risk_ros'


def _files(pattern):
    """Return the files matching ``pattern`` (relative to setup.py), sorted."""
    # pip and colcon both run setup.py from its own directory.
    return sorted(path for path in glob(pattern) if os.path.isfile(path))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', _files('config/*.yaml')),
        ('share/' + package_name + '/config/sros2', _files('config/sros2/*.xml')),
        ('share/' + package_name + '/launch', _files('launch/*.py')),
        ('share/' + package_name + '/examples', _files('examples/*.yaml')),
    ],
    python_requires='>=3.10',
    install_requires=[
        # rclpy and the message packages come from ROS (or the ros-jazzy-* wheels);
        # they are deliberately not listed here.
        'numpy',
        'scipy',
        'pyyaml',
        'numba',
        'pyproj',     # WGS84 fixes (tracking/geodetic.py)
    ],
    extras_require={
        'plot': ['matplotlib'],
        'bag': ['rosbags'],
        # drone-risk map: WGS84, NetCDF, its progress bar and picture
        'map': ['pyproj', 'xarray', 'netCDF4', 'tqdm', 'matplotlib'],
        # drone-risk map --scheduler: a Dask distributed cluster (no rosdep key)
        'cluster': ['dask[distributed]'],
        # colcon test runs pytest only for a package that names pytest here (the ament_python
        # convention); without it colcon falls back to unittest, which finds no test.
        'test': ['pytest', 'hypothesis', 'catkin_pkg'],
    },
    # numba caches its compiled kernels beside the sources: they must be files, not a zip.
    zip_safe=False,
    maintainer='drone_risk_ros maintainers',
    maintainer_email='drone-risk@example.com',
    description='Collision probability between an intruding drone and a commercial aircraft '
                'from collision-course trajectory planning (ROS 2 node and command line).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'drone-risk = drone_risk_ros.tools.cli:main',
            'drone_risk_node = drone_risk_ros.ros.node:main',
            'drone-risk-replay = drone_risk_ros.tools.replay:main',
            'drone-risk-monitor = drone_risk_ros.tools.monitor:main',
        ],
    },
)
