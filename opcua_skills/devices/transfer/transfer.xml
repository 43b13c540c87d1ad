<?xml version="1.0" encoding="UTF-8"?>
<!-- The box-transfer task: both slides to their stations, the arm to the box, grip, the arm to the
     outfeed station, release. Each step is Fallback(its postcondition, the skill), so a run that
     finds a step done skips it. -->
<root BTCPP_format="4" main_tree_to_execute="TransferBox">
  <BehaviorTree ID="TransferBox">
    <Fallback name="TransferBox">
      <Gripper.BoxPlaced/>
      <Sequence name="Transfer">
        <Fallback name="InfeedPowered"><SlideIn.PoweredOn/><SlideIn.PowerOn/></Fallback>
        <Fallback name="OutfeedPowered"><SlideOut.PoweredOn/><SlideOut.PowerOn/></Fallback>
        <SlideIn.MoveAbsolute name="InfeedToStation" Target="0.3"/>
        <SlideOut.MoveAbsolute name="OutfeedToStation" Target="0.7"/>
        <Picker.MoveTo name="ArmToBox" X="0.5" Y="-0.3" Z="0.3"/>
        <Fallback name="Gripped"><Gripper.Holding/><Gripper.Grip X="0.5" Y="-0.3" Z="0.3"/></Fallback>
        <Picker.MoveTo name="ArmToOutfeed" X="0.5" Y="0.3" Z="0.302"/>
        <Gripper.Release X="0.5" Y="0.3" Z="0.302"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
