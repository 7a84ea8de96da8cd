"""mgt_twin -- a ROS 2 digital twin of the MITIS MICRO-10 recuperated micro gas turbine.

The folders are the layers:

* the physics core -- ``thermo``, ``components``, ``control``, ``effects``, ``model``
  (kernel, plant, steady points, scenarios, sensors) and ``studies`` (calibration,
  sensitivity, benchmarks) -- is plain Python/numpy/numba and imports nothing from ROS;
* ``io`` reads and writes what users bring and take away (engine config, topic contract,
  bags, CSV logs, synthetic bench runs);
* ``validation`` and ``diagnosis`` compare the twin with measurements;
* ``ros`` holds the thin rclpy adapters (nodes, launcher, replay) around the same objects;
* ``cli`` is the ``mgt-twin`` command line, with the one error mapping.

A test (``test/test_architecture.py``) keeps the core free of ``ros``, ``cli`` and rclpy.
"""
__version__ = "0.1.0"

from .model import jitcache as _jitcache

_jitcache.configure()      # numba's cache keyed by the core's sources (no numba import here)
