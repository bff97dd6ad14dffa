<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="GestureProgram">
  <BehaviorTree ID="GestureProgram">
    <Repeat name="repeat L1:1" num_cycles="3">
      <Sequence name="body">
        <Sequence name="move L2:3">
          <Pick name="pick L2:3" x="0.200" y="0.300" expected="red"/>
          <Place name="place L2:14" x="0.300" y="0.450"/>
        </Sequence>
        <Sequence name="move L3:3">
          <Pick name="pick L3:3" x="0.300" y="0.450" expected="red"/>
          <Place name="place L3:22" x="0.200" y="0.300"/>
        </Sequence>
      </Sequence>
    </Repeat>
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
