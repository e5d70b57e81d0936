//! The setup troubleshooter: from a handling complaint to ranked setup
//! changes, each checked by the simulator.
