imus:
  - port: /dev/imu
    rate: 0
