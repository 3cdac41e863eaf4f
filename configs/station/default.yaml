# StationConfig's defaults (UR5e + tactile gripper, the eight library objects, 10 ms SAP
# steps, 1 s actions), the scenario of every committed model except that those ran with
# use_sampled_output_ports: true (configs/station/main_56b974d.yaml): the same physics,
# and docs/time_step_study.md found the sensed contacts the same within trial noise.
#   drake-tactile view --config configs/station/default.yaml
object: box
objects: [box, ball, cylinder, bell, cone, screw, tetrahedron, diamond]
object_position: [0.45, 0.0, 0.0]
table: true
plant:
  time_step: 0.01
  use_sampled_output_ports: false
  penetration_allowance: 0.001
  stiction_tolerance: 0.0001
  contact_model: hydroelastic_with_fallback
  discrete_contact_approximation: sap
  sap_near_rigid_threshold: 1.0
  contact_surface_representation: polygon
  adjacent_bodies_collision_filters: true
action_period: 1.0
max_joint_step: 0.1
q_start: [-0.3007, -1.6955, 1.9129, -1.7881, -1.5708, 0.0]
joint_range: [1.2, 1.0, 1.2, 1.5, 1.5, 3.1]
arm_kp: [600.0, 600.0, 400.0, 100.0, 100.0, 50.0]
arm_kd: [60.0, 60.0, 40.0, 8.0, 8.0, 4.0]
gripper_open_width: 0.04
gripper_kp: 400.0
gripper_kd: 20.0
gripper_start_open: false
pad:
  hydroelastic_modulus: 200000.0
  hunt_crossley_dissipation: 5.0
  mesh_resolution_hint: 0.005
  friction: 0.5
