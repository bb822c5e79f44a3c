"""The vehicle side of TriSAR SITL: what a real drone would be.

`trisar_fleet.contract` is the public contract that ground-side code may import; everything else in
this package is the vehicle's own business and never imports `trisar_gcs`.
"""
