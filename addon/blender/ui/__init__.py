"""The user interface: settings and preferences, the models offered, operators, panels,
live mode, and the assets."""
