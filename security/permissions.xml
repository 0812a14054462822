<?xml version="1.0" encoding="utf-8"?>
<!-- ehlc's DDS Security permissions (OMG DDS Security 1.1, section 9.4.1.3): what each identity
     may publish and subscribe. A participant takes the grant whose subject_name is its identity
     certificate's subject; a remote participant's grant is checked the same way, so a node only
     matches writers that their grant allows. Signed by the permissions CA into permissions.p7s
     (security/make_test_pki.sh; docs/security.md has the table and the reasons).
     - Writes are narrow: one writer identity per topic but for ehlc_run and ehlc_event, which
       both nodes write. Nobody but the plant writes state, nobody but the controller commands.
     - Reads are wide: every grant subscribes to every ehlc topic. Each ehlc node creates the
       whole topic table (io/src/dds_link.cpp), and creating a topic needs a grant that names it;
       reading is not what this document guards.
     - Setpoints and enable, reset or stop requests come from the operator, not the controller:
       the controller follows them, it does not make them.
     - The subjects are those make_test_pki.sh gives; a deployment puts its own, the validity
       its own, and signs again. Any topic not named is denied (default DENY). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <!-- the controller (`ehlc run --dds`): commands the plant and reports what it does -->
    <grant name="ehlc_controller">
      <subject_name>CN=ehlc-controller,O=ehlc</subject_name>
      <validity>
        <not_before>2024-01-01T00:00:00</not_before>
        <not_after>2034-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>ehlc_actuator_command</topic>
            <topic>ehlc_telemetry</topic>
            <topic>ehlc_loop_statistics</topic>
            <topic>ehlc_rule_base</topic>
            <topic>ehlc_run</topic>
            <topic>ehlc_event</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>ehlc_*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <!-- the plant node (`ehlc plant-node`, or a real drive in its place): the only source of state -->
    <grant name="ehlc_plant">
      <subject_name>CN=ehlc-plant,O=ehlc</subject_name>
      <validity>
        <not_before>2024-01-01T00:00:00</not_before>
        <not_after>2034-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>ehlc_actuator_state</topic>
            <topic>ehlc_run</topic>
            <topic>ehlc_event</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>ehlc_*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <!-- an operator or HMI (`ehlc axis`, a setpoint source): asks, never commands the drive -->
    <grant name="ehlc_operator">
      <subject_name>CN=ehlc-operator,O=ehlc</subject_name>
      <validity>
        <not_before>2024-01-01T00:00:00</not_before>
        <not_after>2034-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>ehlc_setpoint</topic>
            <topic>ehlc_axis_request</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>ehlc_*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <!-- a monitoring tool (`ehlc echo`, `ehlc record`, `ehlc topics`): reads, writes nothing -->
    <grant name="ehlc_monitor">
      <subject_name>CN=ehlc-monitor,O=ehlc</subject_name>
      <validity>
        <not_before>2024-01-01T00:00:00</not_before>
        <not_after>2034-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <subscribe>
          <topics>
            <topic>ehlc_*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
