"""Post-processing of snapshots from any code: SPH estimates, maps, profiles, physics."""
