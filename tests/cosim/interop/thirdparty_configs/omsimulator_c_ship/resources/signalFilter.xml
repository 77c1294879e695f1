<?xml version="1.0"?>
<oms:SignalFilter
  xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
  version="1.0">
  <oms:Variable
    name="swap_c_ship.root.ship.psi_deg"
    type="Real"
    kind="output" />
</oms:SignalFilter>
