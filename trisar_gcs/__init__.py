"""The ground side of TriSAR SITL: what a real ground station would be.

Imports only `trisar_fleet.contract` from the vehicle side.
"""
