"""The robot service: one process per robot, wrapping shared.robot.RobotSystem."""
