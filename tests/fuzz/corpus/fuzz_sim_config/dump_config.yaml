seed: 1
rate_hz: 100
duration_s: 1
gravity: 9.80665
profile:
  type: static
  initial_static_s: 50
  face_hold_s: 10
  face_cycles: 1
  rotation_s: 3
  poses: 40
  hold_min_s: 2
  hold_max_s: 4
  move_min_s: 1
  move_max_s: 2
  turntable_rates: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966]
  spin_s: 10
  ramp_s: 1
  rest_s: 5
acc:  # m/s^2; N m/s^2/sqrt(Hz); K m/s^3/sqrt(Hz)
  T:
    - [1, -0.0021, 0.0034]
    - [0, 1, -0.0017]
    - [0, 0, 1]
  K: [1.0042, 0.9968, 1.0021]
  b: [0.052, -0.081, 0.118]
  noise_density: 0.0091
  random_walk: 0.000198
  bias_instability: []
  quantization: 0
  temp_coeff: [0, 0, 0]
gyr:  # rad/s; N rad/s/sqrt(Hz); K rad/s^2/sqrt(Hz)
  T:
    - [1, -0.0031, 0.0022]
    - [0.0012, 1, -0.0041]
    - [-0.0023, 0.0032, 1]
  K: [0.9981, 1.0032, 1.0011]
  b: [0.0042, -0.0031, 0.0023]
  noise_density: 0.000235
  random_walk: 9.5e-06
  bias_instability: []
  quantization: 0
  temp_coeff: [0, 0, 0]
temperature:
  start_c: 25
  end_c: 25
  time_constant_s: 600
  ref_c: 25
device:
  sensor_id: 1
  transmit_mask: 0x1080D
  precision: 32
  radians: false
  acc_range_g: 16
  gyr_range_dps: 2000
  uart_baud: 921600
  start_ticks: 0
  start_in_command_mode: false
  strict_command_mode: true
  legacy_host_checksum: false
  gyr_i_rad_scale16: 100
  valid_rates: [5, 10, 50, 100, 250, 500]
  model: "LPMS-IG1-SIM"
  firmware: "imurt-sim 0.1.0"
  serial: "SIM0000001"
  filter_version: "imurt-sim-filter 1"
  gyr_calibration_s: 1
faults:
  bit_error_rate: 0
  drop_rate: 0
  drop_xonxoff: false
  garbage_every_s: 0
  garbage_max_bytes: 48
  stall_s: 0
  stall_every_s: 0
  disconnect_after_s: 0
  reappear_after_s: 0
  clock_drift_ppm: 0
  affect_replies: false
