"""SimPy processes of the agents: robots and humans."""
