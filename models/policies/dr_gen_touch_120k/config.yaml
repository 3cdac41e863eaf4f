algo: sac
variant: dr
shape_input: codes
objects: corpus:train
mesh_size: 0.12
total_steps: 350000
seed: 0
episode_steps: 120
station:
  object: box
  objects: [box, ball, cylinder, bell, cone, screw, tetrahedron, diamond]
  mesh_slot: false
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
perception:
  sample_rate: 20.0
  sensor:
    touch_threshold: 0.2
    centroid_weighting: area
    noise:
      position_std: 0.0
      miss_probability: 0.0
      false_touch_probability: 0.0
      seed: 0
  cloud:
    capacity: 4096
    merge_spacing: 0.002
  voxels:
    centre: [0.45, 0.0, 0.09]
    extent: [0.24, 0.24, 0.24]
    resolution: 0.0075
n_envs: 2
learning_rate: 0.0003
buffer_size: 200000
batch_size: 256
learning_starts: 1000
gamma: 0.98
tau: 0.005
gradient_steps: 2
net_arch: [256, 256]
shape_input_scale: 1.0
reward_scale: 0.005
contact_reward: 100.0
init_from: models/policies/dr
checkpoint_every: 2000
policy_name: dr_gen_touch_120k
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
stages: []
