"""ament_python / setuptools build script for mgt_twin.

Built by colcon (``colcon build``) into a ROS 2 workspace, or pip-installed into a venv
(``make install``).  This file must not import ``mgt_twin`` itself (its dependencies need
not be installed when setup.py runs).
"""
import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE_NAME = 'mgt_twin'
HERE = os.path.dirname(os.path.abspath(__file__))


def _tree(src, dest):
    """data_files tuples for every file below ``src``, keeping the sub-folder layout.

    ``config/micro10.yaml`` -> share/mgt_twin/config, ``config/maps/*.yaml`` ->
    share/mgt_twin/config/maps, ``config/scenarios/*.yaml`` -> .../config/scenarios, ...
    Paths are relative to this file's directory (setup.py's working directory under colcon
    and pip).
    """
    groups = {}
    for path in sorted(glob(os.path.join(src, '**', '*'), recursive=True)):
        if not os.path.isfile(path) or '__pycache__' in path.split(os.sep):
            continue
        rel_dir = os.path.relpath(os.path.dirname(path), src)
        target = dest if rel_dir == os.curdir else os.path.join(dest, rel_dir)
        groups.setdefault(target, []).append(path)
    return sorted(groups.items())


def _files(pattern):
    return sorted(p for p in glob(pattern) if os.path.isfile(p))


os.chdir(HERE)  # globs below are relative to the package root, whoever calls setup.py

setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={'mgt_twin': ['thermo/data/*.yaml'], 'mgt_truth': ['data/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
        *_tree('config', 'share/' + PACKAGE_NAME + '/config'),
        *_tree('bags', 'share/' + PACKAGE_NAME + '/bags'),
        ('share/' + PACKAGE_NAME + '/msg_defs', _files('msg_defs/*')),
        ('share/' + PACKAGE_NAME + '/launch', _files('launch/*.py')),
    ],
    python_requires='>=3.10',
    # rclpy and the ROS message packages are deliberately NOT listed: they come from a
    # sourced ROS 2 distribution or from the ros-* wheels in requirements-ros.txt.
    install_requires=[
        'numpy<2.4',
        'scipy',
        'pyyaml',
        'numba',
        'matplotlib',
        'tqdm',
        'rosbags',
        'mcap',
        'mcap-ros2-support',
        'scikit-learn',     # the healthy baseline (studies/baseline.py)
        'cantera',          # the independent truth engine's gas tables (mgt_truth, bench-diagnosis)
        'psutil',           # node memory in the soak of the live graph (bench --soak)
        'dask[distributed]',  # cases on a Dask cluster (mgt_twin/jobs/scaleout.py)
        'threadpoolctl',    # one BLAS thread per case (mgt_twin/jobs/scaleout.py)
    ],
    zip_safe=True,
    maintainer='mgt_twin developers',
    maintainer_email='mgt-twin@example.invalid',
    description='ROS 2 digital twin of the MITIS MICRO-10 10 kWe recuperated micro gas turbine',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'mgt-twin = mgt_twin.cli.main:main',
            'plant_node = mgt_twin.ros.nodes.plant_node:main',
            'irb_speed_controller_node = mgt_twin.ros.nodes.irb_node:main',
            'fuel_controller_node = mgt_twin.ros.nodes.fuel_node:main',
            'sensor_noise_node = mgt_twin.ros.nodes.sensor_node:main',
            'clock_node = mgt_twin.ros.nodes.clock_node:main',
            'residual_monitor_node = mgt_twin.ros.nodes.residual_monitor_node:main',
        ],
    },
)
