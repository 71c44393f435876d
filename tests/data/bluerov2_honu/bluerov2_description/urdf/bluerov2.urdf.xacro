<?xml version="1.0"?>
<!--
  BlueROV2 description, configured from config/bluerov2.yaml at build time.

  - `variant: standard|heavy` selects the 6-thruster hull or the Heavy kit
    (heavy frame mesh + 8-thruster vectored layout).
  - `accessories:` is a list of {type, name, xyz, rpy}; each is mounted by the
    recursive dispatcher in accessories.xacro.

  Still a pure description (no Gazebo tags/plugins; those live in bluerov2_gazebo).
-->
<robot xmlns:xacro="http://ros.org/wiki/xacro" name="bluerov2">

  <!-- Relative includes so they resolve at build time. -->
  <xacro:include filename="thruster.xacro"/>
  <xacro:include filename="accessories.xacro"/>

  <!-- Config file: REMAP'd to the source config at build time; the default is the
       installed copy for manual/runtime use (lazy - not evaluated when REMAP'd). -->
  <xacro:arg name="config_file"
             default="$(find bluerov2_description)/config/bluerov2.yaml"/>
  <xacro:property name="cfg" value="${xacro.load_yaml('$(arg config_file)')}"/>
  <xacro:property name="heavy" value="${cfg.get('variant', 'standard') == 'heavy'}"/>

  <!-- ======================= Buoyancy sizing =======================
       The Buoyancy world plugin (in bluerov2_gazebo) derives displaced volume
       from base_link's collision. Size that box analytically so the WHOLE vehicle
       (base + thrusters + configured accessories) is slightly positively buoyant:
         water_density * volume = total_mass * (1 + buoyancy_margin)
       Keep the real footprint per variant; solve for the box height. The tunable
       constants are water_density, buoyancy_margin and buoyancy_cob_z. -->
  <xacro:property name="water_density"   value="1025.0"/>   <!-- seawater kg/m^3 -->
  <xacro:property name="buoyancy_margin" value="0.0002"/>   <!-- 0.02% positive: near-neutral (~1.6 cm/s terminal fail-safe rise) -->
  <xacro:property name="buoyancy_cob_z"  value="0.06"/>     <!-- centre of buoyancy z (box centre), kept above CoM -->
  <xacro:property name="footprint_x" value="0.457"/>
  <xacro:property name="footprint_y" value="${0.575 if heavy else 0.338}"/>

  <!-- Hull masses chosen so the all-up vehicle (hull + real 0.344 kg T200s)
       matches the reference in-air masses: ~11.5 kg standard, ~15.5 kg heavy. -->
  <xacro:property name="base_mass"     value="${12.75 if heavy else 9.4}"/>
  <xacro:property name="n_thrusters"   value="${8 if heavy else 6}"/>
  <xacro:property name="thruster_mass" value="0.344"/>
  <xacro:property name="hull_height"   value="0.065"/>  <!-- effective slab height for inertia -->
  <xacro:property name="acc_mass_total"
    value="${fsum([accessory_mass[a['type']] for a in cfg.get('accessories', [])])}"/>
  <xacro:property name="total_mass"
    value="${base_mass + n_thrusters * thruster_mass + acc_mass_total}"/>
  <!-- The Buoyancy plugin sums EVERY collision in the model, so accessories
       that carry collisions (the claws) already displace water; shrink the
       hull box by their volume to keep total displacement on target. -->
  <xacro:property name="acc_volume_total"
    value="${fsum([accessory_volume[a['type']] for a in cfg.get('accessories', [])])}"/>
  <xacro:property name="buoyancy_volume"
    value="${total_mass * (1.0 + buoyancy_margin) / water_density - acc_volume_total}"/>
  <xacro:property name="buoyancy_height"
    value="${buoyancy_volume / (footprint_x * footprint_y)}"/>

  <!-- ===================== Base link (hull) ===================== -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.011" rpy="0 0 0"/>
      <mass value="${base_mass}"/>
      <!-- Box-slab inertia from the variant footprint, so heavy gets the wider
           hull's tensor instead of inheriting the standard one. -->
      <inertia ixx="${base_mass/12.0 * (footprint_y**2 + hull_height**2)}" ixy="0.0" ixz="0.0"
               iyy="${base_mass/12.0 * (footprint_x**2 + hull_height**2)}" iyz="0.0"
               izz="${base_mass/12.0 * (footprint_x**2 + footprint_y**2)}"/>
    </inertial>

    <!-- The DAVE hull meshes are authored in 25 mm units with a +90-deg-about-Y
     node transform, so 0.025 puts them in metres: 0.450 x 0.339 x 0.250 m,
     matching the real 457 x 338 x 254 mm and footprint_x/footprint_y above.
     Both variant meshes share the scale. -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <xacro:if value="${heavy}">
          <mesh filename="package://bluerov2_description/meshes/bluerov2_heavy.dae"
                scale="0.025 0.025 0.025"/>
        </xacro:if>
        <xacro:unless value="${heavy}">
          <mesh filename="package://bluerov2_description/meshes/bluerov2.dae"
                scale="0.025 0.025 0.025"/>
        </xacro:unless>
      </geometry>
    </visual>

    <!-- Buoyancy/contact collision: footprint per variant, height solved above so
         the whole vehicle is ~buoyancy_margin positively buoyant. Doubles as the
         coarse contact box. Centred at the configured centre of buoyancy. -->
    <collision>
      <origin xyz="0 0 ${buoyancy_cob_z}" rpy="0 0 0"/>
      <geometry>
        <box size="${footprint_x} ${footprint_y} ${buoyancy_height}"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================== Thrusters ===================== -->
  <!-- Horizontal vectored thrusters 1-4 (identical for both variants). -->
  <xacro:t200_thruster number="1" xyz="0.14 -0.092 0.0"
                       rpy="-1.571 1.571 -0.785" spin="ccw" visual_rpy="-1.571 0 0"/>
  <xacro:t200_thruster number="2" xyz="0.14 0.092 0.0"
                       rpy="-1.571 1.571 -2.356" spin="ccw" visual_rpy="-1.571 0 0"/>
  <xacro:t200_thruster number="3" xyz="-0.15 -0.092 0.0"
                       rpy="-1.571 1.571 0.785" spin="cw" visual_rpy="1.571 0 0"/>
  <xacro:t200_thruster number="4" xyz="-0.15 0.092 0.0"
                       rpy="-1.571 1.571 2.356" spin="cw" visual_rpy="1.571 0 0"/>

  <!-- Vertical thrusters: 4 corner (heavy) or 2 centre (standard). -->
  <xacro:if value="${heavy}">
    <xacro:t200_thruster number="5" xyz="0.118 -0.215 0.064"
                         rpy="0 0 0" spin="ccw" visual_rpy="-1.571 0 1.571"/>
    <xacro:t200_thruster number="6" xyz="0.118 0.215 0.064"
                         rpy="0 0 0" spin="cw" visual_rpy="1.571 0 1.571"/>
    <xacro:t200_thruster number="7" xyz="-0.118 -0.215 0.064"
                         rpy="0 0 0" spin="cw" visual_rpy="1.571 0 1.571"/>
    <xacro:t200_thruster number="8" xyz="-0.118 0.215 0.064"
                         rpy="0 0 0" spin="ccw" visual_rpy="-1.571 0 1.571"/>
  </xacro:if>
  <xacro:unless value="${heavy}">
    <xacro:t200_thruster number="5" xyz="0.0 -0.109 0.077"
                         rpy="0 0 0" spin="ccw" visual_rpy="-1.571 0 1.571"/>
    <xacro:t200_thruster number="6" xyz="0.0 0.109 0.077"
                         rpy="0 0 0" spin="cw" visual_rpy="1.571 0 1.571"/>
  </xacro:unless>

  <!-- ===================== Accessories (from config) ===================== -->
  <xacro:mount_accessories items="${cfg.get('accessories', [])}"/>

</robot>
