# Loop closures of precision_hexapod.urdf: written by urdf/write_precision_hexapod.py.
urdf: precision_hexapod.urdf
tip_frame: tool_center_point
closures:
  - name: strut1_ball_joint
    type: point3d
    frame1: strut1_ball
    frame2: top_plate_socket1
  - name: strut2_ball_joint
    type: point3d
    frame1: strut2_ball
    frame2: top_plate_socket2
  - name: strut3_ball_joint
    type: point3d
    frame1: strut3_ball
    frame2: top_plate_socket3
  - name: strut4_ball_joint
    type: point3d
    frame1: strut4_ball
    frame2: top_plate_socket4
  - name: strut5_ball_joint
    type: point3d
    frame1: strut5_ball
    frame2: top_plate_socket5
  - name: strut6_ball_joint
    type: point3d
    frame1: strut6_ball
    frame2: top_plate_socket6
