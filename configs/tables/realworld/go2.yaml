# Real-world trials (Table "Real-world execution efficiency"), robot side: Unitree Go2 EDU, Insta360
# X-series in UVC mode at 1920x960 mounted 1.5 m above ground, synchronous execution (request, wait,
# execute the CGE prefix, request again). robot.server_url is a placeholder for the GPU server
# (commands/table_realworld.sh server, preset tables/realworld/server). The setting of a trial
# (Hallway, Office, Campus; per-setting SR / NE of Figure "Real-world navigation performance") is
# 'panovln serve-robot --setting NAME'.
extends: tables/main/base
description: 'Table "Real-world execution efficiency": Go2 client, Insta360 1920x960 at 1.5 m, synchronous execution'
sim:
  camera_height_m: 1.5
robot:
  server_url: http://gpu-server:8765  # placeholder: your policy server
  token_env: PANOVLN_TOKEN  # the bearer token the server (tables/realworld/server) expects
  asynchronous: false
  camera: "0"
  camera_width: 1920
  camera_height: 960
  network_interface: eth0
