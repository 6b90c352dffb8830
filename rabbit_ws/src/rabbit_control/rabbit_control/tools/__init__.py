"""Graph introspection and commands without ros2cli: ``rabbit topic|node|param|cmd`` (tools.cli)."""
