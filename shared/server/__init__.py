"""The server system (thesis §4.2): merged map, goal evaluation and assignment, as pure logic."""
