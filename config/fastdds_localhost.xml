<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of every mgt_twin process: user data over UDPv4 on the
  loopback interface, not over shared memory.

  Who uses it: mgt_twin.ros.domain.localhost_environ sets FASTDDS_DEFAULT_PROFILES_FILE to
  this file (unless it is set already) in every process that starts rclpy: the nodes
  (ros2 run / mgt-twin launch), the launcher, replay, bench probes and the tests.  Discovery
  stays what ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST makes it (rmw_fastrtps: unicast to
  127.0.0.1, no multicast); this profile only says where the participant receives its user
  data, so nothing leaves the host either way.

  Why (measured here, docs/benchmarks.md "Session 9", tools/dds_wedge.py): under the
  LOCALHOST range rmw_fastrtps 9.3 always adds Fast DDS's shared-memory transport, and with
  it a participant SIGKILLed while data flows can wedge a *live* one for good: a writer
  blocked in SharedMemManager::Port::regenerate_port on the dead peer's port mutex, so that
  every later publish of that process waits (4 of 4 kill loops with shared memory wedged,
  after 6 to 10 kills); or a new reader that never receives.  Such a node is alive and
  silent: nobody reports it lost.  With the data locators below the shared-memory ports are
  never opened (no /dev/shm/fastdds_port* files), and the same kill loops ran clean.

  Provenance: assumed (middleware configuration, not an engine figure); check: see above.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="mgt_twin_localhost" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
