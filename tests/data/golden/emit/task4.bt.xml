<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="GestureProgram">
  <BehaviorTree ID="GestureProgram">
    <LoopString name="for-each L2:1" queue="block_large;cube_small;cube_mid" value="{e1}" if_empty="SUCCESS">
      <IfThenElse name="if L3:3">
        <WidthWithin name="pinch 0.04 L3:10" object="{e1}" min="0.030" max="0.050"/>
        <Sequence name="move L4:5">
          <Pick name="pick L4:5" object="{e1}"/>
          <Place name="place L5:5" x="0.300" y="-0.350" on="box"/>
        </Sequence>
        <AlwaysSuccess name="no branch holds"/>
      </IfThenElse>
    </LoopString>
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
