"""Thin rclpy adapters around the mgt_twin physics objects.

``plant_node`` (Plant), ``irb_node`` (IRBSpeedController), ``fuel_node`` (FuelController),
``sensor_node`` (SensorEmulator); shared helpers in ``common``.  Each node module has a
``main()`` (``python -m mgt_twin.ros.nodes.<node> --ros-args --params-file config/nodes.yaml``)
and a node class that can be composed with the others in one process.
"""
