<?xml version="1.0" encoding="UTF-8" ?>
<!-- The Fast DDS default participant profile of every process of this project (io/dds_transport.py):
     user data is received on UDPv4 loopback only, never through a shared-memory port (docs/reliability.md). -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="tifs_vss_udp_data" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
