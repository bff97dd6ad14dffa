<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="GestureProgram">
  <BehaviorTree ID="GestureProgram">
    <Sequence name="program">
      <Repeat name="repeat L2:1" num_cycles="2">
        <IfThenElse name="if L3:3">
          <WidthWithin name="pinch 0.07 L3:10" x="0.450" y="0.060" expected="block_large" min="0.060" max="0.080"/>
          <Sequence name="move L4:5">
            <Pick name="pick L4:5" x="0.450" y="0.060" expected="block_large"/>
            <Place name="place L4:24" x="0.050" y="-0.550" on="tray"/>
          </Sequence>
          <IfThenElse name="if L6:3">
            <ObjectPresent name="yes L6:10" x="0.550" y="-0.150" expected="plate_3"/>
            <Sequence name="move L7:5">
              <Pick name="pick L7:5" x="0.550" y="-0.150" expected="plate_3"/>
              <Place name="place L7:25" x="0.600" y="0.200"/>
            </Sequence>
            <Sequence name="move L10:5">
              <Pick name="pick L10:5" x="0.200" y="0.300" expected="red"/>
              <Place name="place L10:16" x="0.300" y="-0.350" on="box"/>
            </Sequence>
          </IfThenElse>
        </IfThenElse>
      </Repeat>
      <Sequence name="while L13:1">
        <Script code="while_1_iterations := 0"/>
        <Fallback>
          <KeepRunningUntilFailure>
            <Sequence name="iteration">
              <Sequence name="and">
                <ObjectPresent name="yes L13:6" x="0.400" y="0.100" expected="cube_small"/>
                <WidthWithin name="pinch 0.04 L13:10" x="0.400" y="0.100" expected="cube_small" min="0.030" max="0.050"/>
              </Sequence>
              <Script code="while_1_iterations += 1"/>
              <ScriptCondition name="guard" code="while_1_iterations &lt;= 100"/>
              <Sequence name="move L14:3">
                <Pick name="pick L14:3" x="0.400" y="0.100" expected="cube_small"/>
                <Place name="place L14:21" x="0.100" y="0.400"/>
              </Sequence>
            </Sequence>
          </KeepRunningUntilFailure>
          <Inverter name="done when the condition fails">
            <Sequence name="and">
              <ObjectPresent name="yes L13:6" x="0.400" y="0.100" expected="cube_small"/>
              <WidthWithin name="pinch 0.04 L13:10" x="0.400" y="0.100" expected="cube_small" min="0.030" max="0.050"/>
            </Sequence>
          </Inverter>
        </Fallback>
      </Sequence>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Pick">
      <input_port name="x" type="double">Pick the topmost object whose footprint contains (x, y), metres</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: pick this object (the current element of a for-each) wherever it is</input_port>
      <input_port name="expected" type="std::string">The object seen at (x, y) when the program was compiled (informational)</input_port>
    </Action>
    <Action ID="Place">
      <input_port name="x" type="double">Lower the held object, centred above (x, y), onto whatever is under its footprint</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="on" type="std::string">If given: place on top of this object, wherever it stands now (x, y: where it stood at compile time)</input_port>
    </Action>
    <Condition ID="ObjectPresent">
      <input_port name="x" type="double">SUCCESS if an object's footprint contains (x, y)</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element still stands where its iteration began</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
    </Condition>
    <Condition ID="ObjectAbsent">
      <input_port name="x" type="double">SUCCESS if no object's footprint contains (x, y)</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element no longer stands where its iteration began</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
    </Condition>
    <Condition ID="WidthWithin">
      <input_port name="x" type="double">SUCCESS if the topmost object at (x, y) is there and its width lies in [min, max]</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element's width lies in [min, max]</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
      <input_port name="min" type="double">Smallest width, metres (width = the smaller horizontal extent)</input_port>
      <input_port name="max" type="double">Largest width, metres</input_port>
    </Condition>
  </TreeNodesModel>
</root>
