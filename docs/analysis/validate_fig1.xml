<mujoco model="trunkrs-chain">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="6.25e-06" gravity="0.0 0.0 0" integrator="implicit" cone="elliptic" impratio="10.0" noslip_iterations="20"/>
  <worldbody>
    <geom type="capsule" fromto="0.0 0.2 -0.05 0.0 0.2 0.05" size="0.049" contype="0" conaffinity="1" rgba="0.8 0.2 0.2 1" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
      <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
      <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
      <body name="link2" pos="0.04 0 0">
        <joint name="j2" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
        <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
        <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
        <body name="link3" pos="0.04 0 0">
          <joint name="j3" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
          <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
          <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
          <body name="link4" pos="0.04 0 0">
            <joint name="j4" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
            <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
            <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
            <body name="link5" pos="0.04 0 0">
              <joint name="j5" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
              <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
              <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
              <body name="link6" pos="0.04 0 0">
                <joint name="j6" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
                <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
                <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
                <body name="link7" pos="0.04 0 0">
                  <joint name="j7" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
                  <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
                  <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
                  <body name="link8" pos="0.04 0 0">
                    <joint name="j8" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
                    <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
                    <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
                    <body name="link9" pos="0.04 0 0">
                      <joint name="j9" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
                      <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
                      <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
                      <body name="link10" pos="0.04 0 0">
                        <joint name="j10" type="hinge" axis="0 0 1" damping="0.005" stiffness="0.0" springref="0.0" armature="0"/>
                        <inertial pos="0.02 0 0" mass="0.003" diaginertia="1e-12 1e-12 1e-12"/>
                        <geom type="capsule" fromto="0 0 0 0.04 0 0" size="0.001" contype="1" conaffinity="0" condim="3" friction="10.0 0.005 0.0001" solref="1.25e-05 1.0" solimp="0.99 0.9999 0.001 0.5 2.0"/>
                        <site name="tip" pos="0.04 0 0"/>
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
  </worldbody>
  <actuator>
    <motor name="base" joint="j1" gear="1" ctrllimited="false"/>
  </actuator>
  <keyframe>
    <key name="start" qpos="-0.2618 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0" qvel="0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0" ctrl="0.085"/>
  </keyframe>
</mujoco>
