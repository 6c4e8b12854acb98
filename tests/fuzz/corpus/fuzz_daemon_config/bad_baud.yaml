imus: [ {port: /dev/imu, baud: 12345} ]
