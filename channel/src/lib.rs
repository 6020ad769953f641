//! Radio engine of skylane: ground-to-air channels, the UAV-HAPS link, association,
//! handovers and rewards. Geometry in, link budgets out; no I/O.
