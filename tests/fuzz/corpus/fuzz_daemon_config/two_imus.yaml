imus:
  - port: /dev/ttyUSB0
    rate: 500
    namespace: imu_a
    outputs: [quaternion, mag, temperature]
  - port: can:can0
    rate: 100
    namespace: imu_b
    threads: 2
    read_period_ms: 5
publication:
  network: loopback
  domain_id: 7
  depth: 10
socket: ""
