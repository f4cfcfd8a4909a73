"""The pieces every stage shares: errors, parameters, the operation table, nodes,
the IR types, file and image I/O."""
