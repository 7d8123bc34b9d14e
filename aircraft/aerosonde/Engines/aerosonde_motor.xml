<?xml version="1.0"?>
<!-- Electric motor of about 1 kW shaft power (JSBSim electric_engine: power = throttle * max).
     See ../README.md for why 1 kW. -->
<electric_engine name="aerosonde_motor">
  <power unit="WATTS"> 1000.0 </power>
</electric_engine>
