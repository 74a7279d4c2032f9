"""Input formats (DH tables, URDF, robodyn YAML) turned into :class:`robodyn.Robot`."""
