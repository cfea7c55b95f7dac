<?xml version="1.0"?>
<!-- A small precision hexapod in CAD-exporter style: written by urdf/write_precision_hexapod.py -->
<robot name="precision_hexapod">
  <link name="base_plate"/>
  <link name="top_plate">
    <inertial>
      <origin xyz="0.0 0.0 0.006000000000000005" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001368" ixy="-1.8022185673934456e-21" ixz="0.0" iyy="0.001368" iyz="0.0" izz="0.0027"/>
    </inertial>
  </link>
  <joint name="top_plate_float" type="floating">
    <parent link="base_plate"/>
    <child link="top_plate"/>
    <origin xyz="0.0 0.0 0.104" rpy="0.0 0.0 0.5235987755982988"/>
  </joint>
  <link name="tool_center_point"/>
  <joint name="tcp_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="tool_center_point"/>
    <origin xyz="0.0 0.0 0.006000000000000005" rpy="0.0 0.0 -0.023598775598298816"/>
  </joint>
  <link name="strut1_cross"/>
  <joint name="strut1_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut1_cross"/>
    <origin xyz="0.09659258262890684 -0.025881904510252074 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.5653182753893833 -0.8098782632992806 0.15656451113235936"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut1_housing">
    <inertial>
      <origin xyz="-0.017511899795010284 -0.005348830029999766 0.035562949580703954" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="5.4021334584097336e-05" ixy="-3.6343252096288334e-06" ixz="2.416366260752488e-05" iyy="6.48099326716347e-05" iyz="7.380542699698312e-06" izz="1.6848732744267974e-05"/>
    </inertial>
  </link>
  <joint name="strut1_pivot_b" type="revolute">
    <parent link="strut1_cross"/>
    <child link="strut1_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.699105572136085 0.5711531838781949 0.4301574590241092"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut1_rod">
    <inertial>
      <origin xyz="-0.01498780565961811 -0.0045778713865646985 0.03043705041929605" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.615266730655495e-05" ixy="-1.8593132837920708e-06" ixz="1.236207996802497e-05" iyy="3.167209184360693e-05" iyz="3.7758704275518425e-06" izz="7.135240849838126e-06"/>
    </inertial>
  </link>
  <joint name="strut1_drive" type="prismatic">
    <parent link="strut1_housing"/>
    <child link="strut1_rod"/>
    <origin xyz="-0.021666470303085595 -0.00661780094437631 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.4377974948752571 -0.13372075074999415 0.8890737395175988"/>
    <limit lower="-0.015024270677125987" upper="0.014975729322873998" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut1_ball"/>
  <joint name="strut1_ball_mount" type="fixed">
    <parent link="strut1_rod"/>
    <child link="strut1_ball"/>
    <origin xyz="-0.032499705454628394 -0.009926701416564465 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket1"/>
  <joint name="top_plate_socket1_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket1"/>
    <origin xyz="0.015529142706151257 -0.05795554957734409 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="strut2_cross"/>
  <joint name="strut2_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut2_cross"/>
    <origin xyz="0.09659258262890684 0.025881904510252074 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.39469099711233496 -0.8599099219967021 0.3236880332204087"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut2_housing">
    <inertial>
      <origin xyz="-0.017511899795010284 0.005348830029999766 0.035562949580703954" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="5.4021334584097336e-05" ixy="3.6343252096288334e-06" ixz="2.416366260752488e-05" iyy="6.48099326716347e-05" iyz="-7.380542699698312e-06" izz="1.6848732744267974e-05"/>
    </inertial>
  </link>
  <joint name="strut2_pivot_b" type="revolute">
    <parent link="strut2_cross"/>
    <child link="strut2_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.8078071368089167 -0.49261921082158733 -0.32368803322040873"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut2_rod">
    <inertial>
      <origin xyz="-0.01498780565961811 0.0045778713865646985 0.03043705041929605" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.615266730655495e-05" ixy="1.8593132837920708e-06" ixz="1.236207996802497e-05" iyy="3.167209184360693e-05" iyz="-3.7758704275518425e-06" izz="7.135240849838126e-06"/>
    </inertial>
  </link>
  <joint name="strut2_drive" type="prismatic">
    <parent link="strut2_housing"/>
    <child link="strut2_rod"/>
    <origin xyz="-0.021666470303085595 0.00661780094437631 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.4377974948752571 -0.13372075074999415 -0.8890737395175988"/>
    <limit lower="-0.014975729322873998" upper="0.015024270677125987" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut2_ball"/>
  <joint name="strut2_ball_mount" type="fixed">
    <parent link="strut2_rod"/>
    <child link="strut2_ball"/>
    <origin xyz="-0.032499705454628394 0.009926701416564465 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket2"/>
  <joint name="top_plate_socket2_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket2"/>
    <origin xyz="0.0579555495773441 0.015529142706151246 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="strut3_cross"/>
  <joint name="strut3_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut3_cross"/>
    <origin xyz="-0.025881904510252088 0.09659258262890684 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.3775384933892933 0.8200178330105171 0.43015745902410923"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut3_housing">
    <inertial>
      <origin xyz="0.013388172584010023 -0.012491335076006527 0.035562949580703954" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="5.896536519259759e-05" ixy="6.48876261232821e-06" ixz="-1.847356877541697e-05" iyy="5.9865902063134466e-05" iyz="1.7236074316743523e-05" izz="1.684873274426798e-05"/>
    </inertial>
  </link>
  <joint name="strut3_pivot_b" type="revolute">
    <parent link="strut3_cross"/>
    <child link="strut3_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.8633873451686207 -0.4796351176223091 0.15656451113235942"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut3_rod">
    <inertial>
      <origin xyz="0.01145845574583198 -0.010690884754931119 0.03043705041929605" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.8682023171986144e-05" ixy="3.319637573575128e-06" ixz="-9.451039695670794e-06" iyy="2.914273597817575e-05" iyz="8.817940082148425e-06" izz="7.135240849838129e-06"/>
    </inertial>
  </link>
  <joint name="strut3_drive" type="prismatic">
    <parent link="strut3_housing"/>
    <child link="strut3_rod"/>
    <origin xyz="0.016564418886561336 -0.015454813220625098 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.3347043146002506 -0.31228337690016317 0.8890737395175988"/>
    <limit lower="-0.015024270677125987" upper="0.014975729322873998" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut3_ball"/>
  <joint name="strut3_ball_mount" type="fixed">
    <parent link="strut3_rod"/>
    <child link="strut3_ball"/>
    <origin xyz="0.024846628329842003 -0.023182219830937646 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket3"/>
  <joint name="top_plate_socket3_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket3"/>
    <origin xyz="0.04242640687119285 0.04242640687119286 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="strut4_cross"/>
  <joint name="strut4_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut4_cross"/>
    <origin xyz="-0.07071067811865475 0.07071067811865477 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.2843833814498314 0.8433089340642791 0.4560220763104889"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut4_housing">
    <inertial>
      <origin xyz="0.004123727211000264 -0.017840165106006292 0.03556294958070396" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="6.526020110690314e-05" ixy="2.8544374026993694e-06" ixz="-5.690093832107919e-06" iyy="5.357106614882892e-05" iyz="2.4616617016441835e-05" izz="1.6848732744267974e-05"/>
    </inertial>
  </link>
  <joint name="strut4_pivot_b" type="revolute">
    <parent link="strut4_cross"/>
    <child link="strut4_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.9531515559112019 0.29985056252472136 0.0398967619947216"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut4_rod">
    <inertial>
      <origin xyz="0.003529349913786132 -0.01526875614149581 0.030437050419296043" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="3.190244824670174e-05" ixy="1.4603242897830537e-06" ixz="-2.91104027235418e-06" iyy="2.5922310903460153e-05" iyz="1.2593810509700267e-05" izz="7.135240849838126e-06"/>
    </inertial>
  </link>
  <joint name="strut4_drive" type="prismatic">
    <parent link="strut4_housing"/>
    <child link="strut4_rod"/>
    <origin xyz="0.0051020514165242645 -0.022072614165001402 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.1030931802750066 0.4460041276501573 -0.8890737395175989"/>
    <limit lower="-0.014975729322874012" upper="0.015024270677125973" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut4_ball"/>
  <joint name="strut4_ball_mount" type="fixed">
    <parent link="strut4_rod"/>
    <child link="strut4_ball"/>
    <origin xyz="0.007653077124786396 -0.0331089212475021 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket4"/>
  <joint name="top_plate_socket4_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket4"/>
    <origin xyz="-0.04242640687119285 0.04242640687119286 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="strut5_cross"/>
  <joint name="strut5_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut5_cross"/>
    <origin xyz="-0.07071067811865477 -0.07071067811865475 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.31375204446555627 -0.8627854543967111 0.3964352586175259"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut5_housing">
    <inertial>
      <origin xyz="0.004123727211000266 0.017840165106006292 0.03556294958070396" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="6.526020110690313e-05" ixy="-2.8544374026993698e-06" ixz="-5.690093832107921e-06" iyy="5.357106614882892e-05" iyz="-2.4616617016441835e-05" izz="1.6848732744267974e-05"/>
    </inertial>
  </link>
  <joint name="strut5_pivot_b" type="revolute">
    <parent link="strut5_cross"/>
    <child link="strut5_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.9438916520313488 0.23807893187025858 -0.22888200327908745"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut5_rod">
    <inertial>
      <origin xyz="0.0035293499137861346 0.01526875614149581 0.030437050419296043" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="3.190244824670173e-05" ixy="-1.4603242897830542e-06" ixz="-2.9110402723541815e-06" iyy="2.5922310903460156e-05" iyz="-1.2593810509700267e-05" izz="7.135240849838126e-06"/>
    </inertial>
  </link>
  <joint name="strut5_drive" type="prismatic">
    <parent link="strut5_housing"/>
    <child link="strut5_rod"/>
    <origin xyz="0.005102051416524267 0.022072614165001402 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.10309318027500665 0.4460041276501573 0.8890737395175989"/>
    <limit lower="-0.015024270677125973" upper="0.014975729322874012" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut5_ball"/>
  <joint name="strut5_ball_mount" type="fixed">
    <parent link="strut5_rod"/>
    <child link="strut5_ball"/>
    <origin xyz="0.0076530771247864 0.0331089212475021 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket5"/>
  <joint name="top_plate_socket5_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket5"/>
    <origin xyz="-0.0579555495773441 0.01552914270615124 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="strut6_cross"/>
  <joint name="strut6_pivot_a" type="revolute">
    <parent link="base_plate"/>
    <child link="strut6_cross"/>
    <origin xyz="-0.025881904510252064 -0.09659258262890684 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.18595720797478316 -0.9468266857786132 0.2625626475714147"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut6_housing">
    <inertial>
      <origin xyz="0.013388172584010007 0.012491335076006527 0.03556294958070396" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="5.896536519259759e-05" ixy="-6.488762612328193e-06" ixz="-1.8473568775416943e-05" iyy="5.9865902063134445e-05" iyz="-1.7236074316743523e-05" izz="1.6848732744267957e-05"/>
    </inertial>
  </link>
  <joint name="strut6_pivot_b" type="revolute">
    <parent link="strut6_cross"/>
    <child link="strut6_housing"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.9237926924316952 -0.07744881928937496 0.37497832177404844"/>
    <limit lower="-0.6" upper="0.6" effort="5.0" velocity="2.0"/>
  </joint>
  <link name="strut6_rod">
    <inertial>
      <origin xyz="0.011458455745831958 0.010690884754931112 0.030437050419296043" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="2.868202317198614e-05" ixy="-3.319637573575121e-06" ixz="-9.45103969567078e-06" iyy="2.9142735978175742e-05" iyz="-8.817940082148425e-06" izz="7.135240849838117e-06"/>
    </inertial>
  </link>
  <joint name="strut6_drive" type="prismatic">
    <parent link="strut6_housing"/>
    <child link="strut6_rod"/>
    <origin xyz="0.01656441888656131 0.015454813220625096 0.044000000000000004" rpy="0.0 0.0 0.0"/>
    <axis xyz="-0.3347043146002502 -0.31228337690016317 -0.889073739517599"/>
    <limit lower="-0.014975729322874026" upper="0.015024270677125959" effort="100.0" velocity="0.05"/>
  </joint>
  <link name="strut6_ball"/>
  <joint name="strut6_ball_mount" type="fixed">
    <parent link="strut6_rod"/>
    <child link="strut6_ball"/>
    <origin xyz="0.024846628329841965 0.02318221983093764 0.066" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="top_plate_socket6"/>
  <joint name="top_plate_socket6_mount" type="fixed">
    <parent link="top_plate"/>
    <child link="top_plate_socket6"/>
    <origin xyz="-0.01552914270615127 -0.05795554957734409 0.006000000000000005" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
