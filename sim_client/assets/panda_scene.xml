<!--
  The simulated work cell: a Franka Emika Panda on a table with three 4 cm cubes.

  World frame: the table top is the plane z = 0 and the robot's base (link0) stands on it at the
  origin, facing +x. Kinematics, joint ranges and inertials are the Franka numbers (DH table and
  franka_ros inertials, as in sim_client's reference notes); the shapes are primitives, not meshes.

  Collision groups, by bitmask rather than a list of excluded pairs: the robot's geoms have
  contype 2 / conaffinity 0, so they never collide with one another (the fingers, the hand and
  the wrist sit closer than any simple shape allows), while the table, the floor and the cubes
  (contype 1 / conaffinity 3) collide with the robot and with each other.

  Grasp stability, measured with MuJoCo 2.2.2 (tests/sim/test_scene.cpp shakes a held cube
  +-10 cm at 1.5 Hz / 1 Hz): the squeeze is real (70 N servo, 35 N per pad, the real hand's
  continuous grasp force) and cones are elliptic with impratio 20 (pyramidal, impratio 1: slip
  1.5 mm instead of 1.1). What slip is left is the soft friction constraint giving way for a
  moment after each 10 Hz target jump; it scales with the contact time constant alone: 1.1 mm at
  solref 0.004, 1.4 at 0.005, 3.1 at 0.01, 6.7 at 0.02, while friction 2, condim 4, impratio
  10 or 100, noslip_iterations 5 or 20, 40 or 140 N of servo force, or spheres instead of a pad
  box changed it by less than 0.05 mm. So pads, cubes and the table top use solref 0.004
  (2 timesteps, the stiffest stable value) with solimp 0.95 0.99; the pads then sink 0.14 mm
  into a squeezed cube. No noslip: it costs time and did not help.
-->
<mujoco model="panda_scene">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicit" cone="elliptic" impratio="20"/>

  <statistic center="0.4 0 0.3" extent="1.2"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <!-- A 1024 shadow map: 4096 made a 64x64 frame 4-5x slower on llvmpipe. -->
    <quality shadowsize="1024"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1"/>
      <geom contype="2" conaffinity="0" group="1" rgba="0.95 0.95 0.95 1"/>
      <general dyntype="none" biastype="affine"/>
      <default class="dark">
        <geom rgba="0.25 0.25 0.27 1"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04"/>
        <geom rgba="0.25 0.25 0.27 1"/>
        <!-- Finger shells (the finger_body geoms below) are smooth: friction 0.1 with
             priority 1, so that it and not the cube's 1 applies. Pushing a cube with
             friction 1 held its face against the finger and slid it along the table
             instead of tipping it over (the Roll demonstration); the pads grasp. -->
        <!-- Pads: stiff contacts (see the top of the file); friction 1, as 2 held no better. -->
        <default class="pad">
          <geom type="box" size="0.0085 0.004 0.0085" pos="0 0.0055 0.0445"
                friction="1 0.005 0.0001"
                solref="0.004 1" solimp="0.95 0.99 0.001" rgba="0.1 0.1 0.1 1"/>
        </default>
      </default>
    </default>
    <default class="cube">
      <geom type="box" size="0.02 0.02 0.02" density="1000" contype="1" conaffinity="3"
            friction="1 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.32 0.34 0.36"
             rgb2="0.26 0.28 0.30" width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="6 6" reflectance="0.05"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.62 0.7" rgb2="0.2 0.22 0.25"
             width="256" height="256"/>
    <material name="table_mat" rgba="0.72 0.66 0.56 1" specular="0.1"/>
  </asset>

  <worldbody>
    <!-- Straight down, so the arm's shadow falls under the hand instead of across the cubes. -->
    <light name="key" pos="0.4 0 2.0" dir="0 0 -1" directional="true" castshadow="true"
           diffuse="0.55 0.55 0.55" specular="0.2 0.2 0.2"/>
    <light name="fill" pos="1.5 0.8 1.2" dir="-0.7 -0.4 -0.6" directional="true" castshadow="false"
           diffuse="0.25 0.25 0.25" specular="0 0 0"/>

    <geom name="floor" type="plane" size="3 3 0.05" pos="0 0 -0.75" material="floor_mat"
          contype="1" conaffinity="3"/>

    <!-- 1.2 m x 1.0 m, x from -0.3 to 0.9, top face at z = 0. -->
    <body name="table" pos="0.3 0 0">
      <!-- The top collides as a plane, the box is only seen: MuJoCo 2.2.2's box-box
           collider sent a cube resting on the box at some yaws (0.44 rad, for one)
           flying at the first step; 17 of 100 random test layouts failed that way. -->
      <geom name="table_top" type="box" size="0.6 0.5 0.025" pos="0 0 -0.025" material="table_mat"
            contype="0" conaffinity="0"/>
      <geom name="table_surface" type="plane" size="0.6 0.5 0.01" pos="0 0 0" rgba="0 0 0 0"
            contype="1" conaffinity="3" friction="1 0.005 0.0001" solref="0.004 1"
            solimp="0.95 0.99 0.001"/>
      <geom name="table_leg1" type="box" size="0.03 0.03 0.35" pos="0.55 0.45 -0.4" contype="0"
            conaffinity="0" material="table_mat"/>
      <geom name="table_leg2" type="box" size="0.03 0.03 0.35" pos="0.55 -0.45 -0.4" contype="0"
            conaffinity="0" material="table_mat"/>
      <geom name="table_leg3" type="box" size="0.03 0.03 0.35" pos="-0.55 0.45 -0.4" contype="0"
            conaffinity="0" material="table_mat"/>
      <geom name="table_leg4" type="box" size="0.03 0.03 0.35" pos="-0.55 -0.45 -0.4" contype="0"
            conaffinity="0" material="table_mat"/>
    </body>

    <!-- The model's 64x64 view: from the front right, beyond the table's corner, looking at
         (0.5, 0, 0.2), so that the test range (x 0.40..0.62, y -0.2..0.2), the hand above it and
         the fingers at home are in the image. From straight ahead the hand hid the cube it held
         in 37 % of the frames of expert episodes; from here in none. A 4 cm cube covers about
         14 pixels of the 64x64 image. -->
    <camera name="front" pos="1.05 -0.55 0.8" xyaxes="0.7071 0.7071 0 -0.4319 0.4319 0.7918"
            fovy="40"/>
    <!-- The video view: from the front, off to the robot's right; the whole robot and table. -->
    <camera name="video" pos="1.45 -1.15 1.05" xyaxes="0.7071 0.7071 0 -0.3121 0.3121 0.8973"
            fovy="45"/>

    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom name="link0_base" type="cylinder" size="0.075 0.07" pos="0 0 0.07"/>
      <geom name="link0_back" class="dark" type="box" size="0.05 0.06 0.02" pos="-0.09 0 0.02"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom name="link1_column" type="capsule" size="0.06" fromto="0 0 -0.18 0 0 -0.03"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_shoulder" type="cylinder" size="0.06 0.06"/>
          <geom name="link2_arm" type="capsule" size="0.06" fromto="0 0 0 0 -0.19 0"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom name="link3_arm" type="capsule" size="0.06" fromto="0 0 -0.12 0 0 0"/>
            <geom name="link3_elbow" type="capsule" size="0.055" fromto="0 0 0 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_elbow" class="dark" type="cylinder" size="0.055 0.055"/>
              <geom name="link4_arm" type="capsule" size="0.055" fromto="0 0 0 -0.0825 0.11 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom name="link5_forearm" type="capsule" size="0.05" fromto="0 0 -0.27 0 0 -0.06"/>
                <geom name="link5_wrist" type="capsule" size="0.045"
                      fromto="0 0 -0.06 0 0.03 -0.02"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom name="link6_wrist" class="dark" type="cylinder" size="0.05 0.05"/>
                  <geom name="link6_arm" type="capsule" size="0.045" fromto="0 0 0 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                      fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom name="link7_flange" class="dark" type="cylinder" size="0.045"
                          fromto="0 0 -0.03 0 0 0.1"/>
                    <!-- The Franka Hand: the flange (joint 7 + 0.107) turned -45 deg about z. -->
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom name="hand_body" type="box" size="0.025 0.095 0.029" pos="0 0 0.029"/>
                      <!-- Franka's TCP, between the fingertips (0.2104 m from joint 7's frame). -->
                      <site name="tcp" pos="0 0 0.1034" size="0.005" rgba="1 0.5 0 0.6" group="4"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint1" class="finger"/>
                        <geom name="left_finger_body" class="finger" type="box"
                              size="0.0095 0.006 0.027" pos="0 0.0135 0.027" priority="1"
                              friction="0.1 0.005 0.0001"/>
                        <geom name="left_pad" class="pad"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_joint2" class="finger"/>
                        <geom name="right_finger_body" class="finger" type="box"
                              size="0.0095 0.006 0.027" pos="0 0.0135 0.027" priority="1"
                              friction="0.1 0.005 0.0001"/>
                        <geom name="right_pad" class="pad"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="red_cube" pos="0.5 -0.15 0.02">
      <freejoint name="red_cube_joint"/>
      <geom name="red_cube_geom" class="cube" rgba="0.85 0.1 0.1 1"/>
    </body>
    <body name="green_cube" pos="0.5 0 0.02">
      <freejoint name="green_cube_joint"/>
      <geom name="green_cube_geom" class="cube" rgba="0.1 0.7 0.15 1"/>
    </body>
    <body name="blue_cube" pos="0.5 0.15 0.02">
      <freejoint name="blue_cube_joint"/>
      <geom name="blue_cube_geom" class="cube" rgba="0.1 0.25 0.9 1"/>
    </body>
  </worldbody>

  <contact>
    <!-- link0 is welded to the world, so the parent-child filter does not cover this pair. -->
    <exclude body1="link0" body2="link1"/>
  </contact>

  <equality>
    <!-- The hand's fingers move together; the gripper servo drives finger_joint1 only. -->
    <joint name="finger_coupling" joint1="finger_joint1" joint2="finger_joint2"
           solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <!-- PD position servos: force = kp * ctrl - kp * q - kv * qdot (general + affine bias, since
       MuJoCo 2.2.2 has no kv on position actuators). -->
  <actuator>
    <general name="actuator1" class="panda" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"
             ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <general name="actuator2" class="panda" joint="joint2" gainprm="4500" biasprm="0 -4500 -450"
             ctrlrange="-1.7628 1.7628" forcerange="-87 87"/>
    <general name="actuator3" class="panda" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"
             ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <general name="actuator4" class="panda" joint="joint4" gainprm="3500" biasprm="0 -3500 -350"
             ctrlrange="-3.0718 -0.0698" forcerange="-87 87"/>
    <general name="actuator5" class="panda" joint="joint5" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <general name="actuator6" class="panda" joint="joint6" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-0.0175 3.7525" forcerange="-12 12"/>
    <general name="actuator7" class="panda" joint="joint7" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <!-- ctrl = opening of one finger in m. The equality passes half the force to the other
         finger, so 70 N saturates at 35 N per pad; kp 5000 reaches it 14 mm before the target,
         i.e. on any cube wider than 3 cm when commanded closed (0). -->
    <general name="gripper" class="panda" joint="finger_joint1" gainprm="5000"
             biasprm="0 -5000 -100" ctrlrange="0 0.04" forcerange="-70 70"/>
  </actuator>

  <keyframe>
    <!-- Arm at Franka's ready posture (TCP at 0.5545 0 0.5211, pointing down), hand open. -->
    <key name="home"
         qpos="0 0 0 -1.57079 0 1.57079 -0.7853 0.04 0.04
               0.5 -0.15 0.02 1 0 0 0
               0.5 0 0.02 1 0 0 0
               0.5 0.15 0.02 1 0 0 0"
         ctrl="0 0 0 -1.57079 0 1.57079 -0.7853 0.04"/>
  </keyframe>
</mujoco>
