<?xml version='1.0' encoding='utf-8'?>
<UANodeSet xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xmlns:uax="http://opcfoundation.org/UA/2008/02/Types.xsd" xmlns:xsd="http://www.w3.org/2001/XMLSchema" xmlns="http://opcfoundation.org/UA/2011/03/UANodeSet.xsd">
  <NamespaceUris>
    <Uri>urn:opcua-skills:types</Uri>
  </NamespaceUris>
  <Aliases>
    <Alias Alias="Boolean">i=1</Alias>
    <Alias Alias="Int32">i=6</Alias>
    <Alias Alias="UInt32">i=7</Alias>
    <Alias Alias="Double">i=11</Alias>
    <Alias Alias="String">i=12</Alias>
    <Alias Alias="NodeId">i=17</Alias>
    <Alias Alias="LocalizedText">i=21</Alias>
    <Alias Alias="BaseDataType">i=24</Alias>
    <Alias Alias="Number">i=26</Alias>
    <Alias Alias="HasModellingRule">i=37</Alias>
    <Alias Alias="HasTypeDefinition">i=40</Alias>
    <Alias Alias="HasSubtype">i=45</Alias>
    <Alias Alias="HasProperty">i=46</Alias>
    <Alias Alias="HasComponent">i=47</Alias>
    <Alias Alias="FromState">i=51</Alias>
    <Alias Alias="ToState">i=52</Alias>
  </Aliases>
  <UAReferenceType NodeId="ns=1;s=IsRealizedBy" BrowseName="1:IsRealizedBy">
    <DisplayName>IsRealizedBy</DisplayName>
    <Description>IsRealizedBy</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=32</Reference>
    </References>
    <InverseName>Realizes</InverseName>
  </UAReferenceType>
  <UAVariableType NodeId="ns=1;s=ConditionVariableType" BrowseName="1:ConditionVariableType" ValueRank="0" DataType="Boolean">
    <DisplayName>ConditionVariableType</DisplayName>
    <Description>ConditionVariableType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=63</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=ConditionVariableType.Expression</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=ConditionVariableType.Predicate</Reference>
    </References>
  </UAVariableType>
  <UAVariable NodeId="ns=1;s=ConditionVariableType.Expression" BrowseName="1:Expression" ParentNodeId="ns=1;s=ConditionVariableType" DataType="String">
    <DisplayName>Expression</DisplayName>
    <Description>Expression</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=ConditionVariableType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String />
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=ConditionVariableType.Predicate" BrowseName="1:Predicate" ParentNodeId="ns=1;s=ConditionVariableType" DataType="String">
    <DisplayName>Predicate</DisplayName>
    <Description>Predicate</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=ConditionVariableType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String />
    </Value>
  </UAVariable>
  <UAVariableType NodeId="ns=1;s=SkillParameterType" BrowseName="1:SkillParameterType" ValueRank="-2" DataType="BaseDataType">
    <DisplayName>SkillParameterType</DisplayName>
    <Description>SkillParameterType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=63</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillParameterType.Required</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillParameterType.Unset</Reference>
    </References>
  </UAVariableType>
  <UAVariable NodeId="ns=1;s=SkillParameterType.Required" BrowseName="1:Required" ParentNodeId="ns=1;s=SkillParameterType" DataType="Boolean">
    <DisplayName>Required</DisplayName>
    <Description>Required</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillParameterType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:Boolean>false</uax:Boolean>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillParameterType.Unset" BrowseName="1:Unset" ParentNodeId="ns=1;s=SkillParameterType" DataType="Number">
    <DisplayName>Unset</DisplayName>
    <Description>Unset</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillParameterType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=80</Reference>
    </References>
  </UAVariable>
  <UAObjectType NodeId="ns=1;s=CapabilityType" BrowseName="1:CapabilityType">
    <DisplayName>CapabilityType</DisplayName>
    <Description>CapabilityType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=58</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=CapabilityType.Description</Reference>
    </References>
  </UAObjectType>
  <UAVariable NodeId="ns=1;s=CapabilityType.Description" BrowseName="1:Description" ParentNodeId="ns=1;s=CapabilityType" DataType="String">
    <DisplayName>Description</DisplayName>
    <Description>Description</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=CapabilityType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String />
    </Value>
  </UAVariable>
  <UAObjectType NodeId="ns=1;s=SkillTransitionEventType" BrowseName="1:SkillTransitionEventType">
    <DisplayName>SkillTransitionEventType</DisplayName>
    <Description>SkillTransitionEventType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=2378</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillTransitionEventType.FromStateCur</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillTransitionEventType.ToStateCur</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillTransitionEventType.SkillName</Reference>
    </References>
  </UAObjectType>
  <UAVariable NodeId="ns=1;s=SkillTransitionEventType.FromStateCur" BrowseName="1:FromStateCur" ParentNodeId="ns=1;s=SkillTransitionEventType" DataType="UInt32">
    <DisplayName>FromStateCur</DisplayName>
    <Description>FromStateCur</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillTransitionEventType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>0</uax:UInt32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillTransitionEventType.ToStateCur" BrowseName="1:ToStateCur" ParentNodeId="ns=1;s=SkillTransitionEventType" DataType="UInt32">
    <DisplayName>ToStateCur</DisplayName>
    <Description>ToStateCur</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillTransitionEventType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>0</uax:UInt32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillTransitionEventType.SkillName" BrowseName="1:SkillName" ParentNodeId="ns=1;s=SkillTransitionEventType" DataType="String">
    <DisplayName>SkillName</DisplayName>
    <Description>SkillName</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillTransitionEventType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String />
    </Value>
  </UAVariable>
  <UAObjectType NodeId="ns=1;s=SkillExecutionStateMachineType" BrowseName="1:SkillExecutionStateMachineType">
    <DisplayName>SkillExecutionStateMachineType</DisplayName>
    <Description>SkillExecutionStateMachineType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=2771</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CurrentState</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Stopped</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Idle</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Aborted</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.Completed</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.IdleToStarting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HeldToUnholding</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StartingToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CompletingToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HoldingToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HeldToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StoppedToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StartingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.IdleToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ResettingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StoppingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HoldingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HeldToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CompletingToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CompletedToAborting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CompletedToResetting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StoppedToResetting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.AbortedToResetting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StartingToExecute</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.HoldingToHeld</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.StoppingToStopped</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.AbortingToAborted</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillExecutionStateMachineType.ResettingToIdle</Reference>
    </References>
  </UAObjectType>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CurrentState" BrowseName="0:CurrentState" ParentNodeId="ns=1;s=SkillExecutionStateMachineType" DataType="LocalizedText">
    <DisplayName>FiniteStateVariableType</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2760</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CurrentState.Id</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CurrentState.Number</Reference>
    </References>
    <Value>
      <uax:LocalizedText>
        <uax:Locale />
        <uax:Text>Idle</uax:Text>
      </uax:LocalizedText>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CurrentState.Id" BrowseName="0:Id" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CurrentState" DataType="NodeId">
    <DisplayName>Id</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CurrentState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:NodeId>
        <uax:Identifier>ns=1;s=SkillExecutionStateMachineType.Idle</uax:Identifier>
      </uax:NodeId>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CurrentState.Number" BrowseName="0:Number" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CurrentState" DataType="UInt32">
    <DisplayName>Number</DisplayName>
    <Description>Number</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CurrentState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>16</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Stopped" BrowseName="1:Stopped" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Stopped</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Stopped.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Stopped.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Stopped" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Stopped</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>4</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Starting" BrowseName="1:Starting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Starting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Starting.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Starting.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Starting" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>8</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Idle" BrowseName="1:Idle" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Idle</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2309</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Idle.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Idle.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Idle" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Idle</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>16</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Resetting" BrowseName="1:Resetting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Resetting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Resetting.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Resetting.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Resetting" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>32768</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Execute" BrowseName="1:Execute" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Execute</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Execute.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Execute.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Execute" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>64</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Stopping" BrowseName="1:Stopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Stopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Stopping.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Stopping.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Stopping" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>128</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Aborting" BrowseName="1:Aborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Aborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Aborting.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Aborting.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Aborting" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>256</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Aborted" BrowseName="1:Aborted" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Aborted</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Aborted.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Aborted.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Aborted" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Aborted</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>512</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Holding" BrowseName="1:Holding" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Holding</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Holding.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Holding.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Holding" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>1024</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Held" BrowseName="1:Held" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Held</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Held.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Held.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Held" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>2048</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Unholding" BrowseName="1:Unholding" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Unholding</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Unholding.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Unholding.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Unholding" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>4096</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Completing" BrowseName="1:Completing" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Completing</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Completing.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Completing.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Completing" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>65536</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.Completed" BrowseName="1:Completed" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>Completed</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2307</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.Completed.StateNumber</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.Completed.StateNumber" BrowseName="0:StateNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.Completed" DataType="UInt32">
    <DisplayName>StateNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.Completed</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>131072</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.IdleToStarting" BrowseName="1:IdleToStarting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>IdleToStarting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.IdleToStarting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Idle</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.IdleToStarting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.IdleToStarting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.IdleToStarting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>1</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding" BrowseName="1:ExecuteToHolding" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ExecuteToHolding</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ExecuteToHolding</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>2</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToUnholding" BrowseName="1:HeldToUnholding" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HeldToUnholding</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HeldToUnholding.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToUnholding.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HeldToUnholding" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HeldToUnholding</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>3</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToStopping" BrowseName="1:StartingToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StartingToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StartingToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StartingToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StartingToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>4</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping" BrowseName="1:ExecuteToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ExecuteToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ExecuteToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>5</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToStopping" BrowseName="1:CompletingToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>CompletingToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CompletingToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CompletingToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>6</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToStopping" BrowseName="1:HoldingToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HoldingToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HoldingToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HoldingToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>7</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToStopping" BrowseName="1:HeldToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HeldToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HeldToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HeldToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HeldToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>8</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping" BrowseName="1:UnholdingToStopping" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>UnholdingToStopping</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.UnholdingToStopping</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>9</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToAborting" BrowseName="1:StoppedToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StoppedToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StoppedToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Stopped</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StoppedToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>10</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToAborting" BrowseName="1:StartingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StartingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StartingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StartingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StartingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>11</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.IdleToAborting" BrowseName="1:IdleToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>IdleToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.IdleToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Idle</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.IdleToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.IdleToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.IdleToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>12</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToAborting" BrowseName="1:ResettingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ResettingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ResettingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ResettingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>13</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting" BrowseName="1:ExecuteToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ExecuteToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ExecuteToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>14</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToAborting" BrowseName="1:StoppingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StoppingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StoppingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StoppingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>15</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToAborting" BrowseName="1:HoldingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HoldingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HoldingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HoldingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>16</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToAborting" BrowseName="1:HeldToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HeldToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HeldToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HeldToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HeldToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HeldToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>17</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting" BrowseName="1:UnholdingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>UnholdingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.UnholdingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>18</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToAborting" BrowseName="1:CompletingToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>CompletingToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CompletingToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CompletingToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>19</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToAborting" BrowseName="1:CompletedToAborting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>CompletedToAborting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CompletedToAborting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Completed</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToAborting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToAborting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CompletedToAborting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>20</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToResetting" BrowseName="1:CompletedToResetting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>CompletedToResetting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CompletedToResetting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Completed</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToResetting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CompletedToResetting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CompletedToResetting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>21</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToResetting" BrowseName="1:StoppedToResetting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StoppedToResetting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StoppedToResetting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Stopped</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToResetting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StoppedToResetting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StoppedToResetting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>22</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.AbortedToResetting" BrowseName="1:AbortedToResetting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>AbortedToResetting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.AbortedToResetting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Aborted</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.AbortedToResetting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.AbortedToResetting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.AbortedToResetting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>23</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToExecute" BrowseName="1:StartingToExecute" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StartingToExecute</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StartingToExecute.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Starting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StartingToExecute.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StartingToExecute" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StartingToExecute</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>24</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting" BrowseName="1:ExecuteToCompleting" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ExecuteToCompleting</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ExecuteToCompleting</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>25</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted" BrowseName="1:CompletingToCompleted" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>CompletingToCompleted</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Completing</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Completed</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.CompletingToCompleted</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>26</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToHeld" BrowseName="1:HoldingToHeld" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>HoldingToHeld</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.HoldingToHeld.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Holding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Held</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToHeld.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.HoldingToHeld" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.HoldingToHeld</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>27</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute" BrowseName="1:UnholdingToExecute" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>UnholdingToExecute</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Unholding</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Execute</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.UnholdingToExecute</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>28</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToStopped" BrowseName="1:StoppingToStopped" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>StoppingToStopped</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.StoppingToStopped.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Stopping</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Stopped</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToStopped.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.StoppingToStopped" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.StoppingToStopped</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>29</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.AbortingToAborted" BrowseName="1:AbortingToAborted" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>AbortingToAborted</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.AbortingToAborted.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Aborting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Aborted</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.AbortingToAborted.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.AbortingToAborted" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.AbortingToAborted</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>30</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToIdle" BrowseName="1:ResettingToIdle" ParentNodeId="ns=1;s=SkillExecutionStateMachineType">
    <DisplayName>ResettingToIdle</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2310</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillExecutionStateMachineType.ResettingToIdle.TransitionNumber</Reference>
      <Reference ReferenceType="FromState">ns=1;s=SkillExecutionStateMachineType.Resetting</Reference>
      <Reference ReferenceType="ToState">ns=1;s=SkillExecutionStateMachineType.Idle</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToIdle.TransitionNumber" BrowseName="0:TransitionNumber" ParentNodeId="ns=1;s=SkillExecutionStateMachineType.ResettingToIdle" DataType="UInt32">
    <DisplayName>TransitionNumber</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillExecutionStateMachineType.ResettingToIdle</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
    </References>
    <Value>
      <uax:UInt32>31</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObjectType NodeId="ns=1;s=SkillType" BrowseName="1:SkillType">
    <DisplayName>SkillType</DisplayName>
    <Description>SkillType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=2391</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Start</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Halt</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Reset</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Suspend</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Resume</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Abort</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.FinalResultData</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ExecutionState</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.StateCur</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.CommandEn</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.CommandOp</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ParameterSet</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Preconditions</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Invariants</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Postconditions</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.Result</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.FailureReason</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.LastRefusal</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillType.Priority</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillType.Cost</Reference>
    </References>
  </UAObjectType>
  <UAMethod NodeId="ns=1;s=SkillType.Start" BrowseName="0:Start" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Start</DisplayName>
    <Description>Start</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAMethod NodeId="ns=1;s=SkillType.Halt" BrowseName="0:Halt" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Halt</DisplayName>
    <Description>Halt</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAMethod NodeId="ns=1;s=SkillType.Reset" BrowseName="0:Reset" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Reset</DisplayName>
    <Description>Reset</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAMethod NodeId="ns=1;s=SkillType.Suspend" BrowseName="0:Suspend" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Suspend</DisplayName>
    <Description>Suspend</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAMethod NodeId="ns=1;s=SkillType.Resume" BrowseName="0:Resume" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Resume</DisplayName>
    <Description>Resume</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAMethod NodeId="ns=1;s=SkillType.Abort" BrowseName="1:Abort" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Abort</DisplayName>
    <Description>Abort</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAMethod>
  <UAObject NodeId="ns=1;s=SkillType.FinalResultData" BrowseName="0:FinalResultData" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>FinalResultData</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=58</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=SkillType.ExecutionState" BrowseName="1:ExecutionState" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>ExecutionState</DisplayName>
    <Description>SkillExecutionStateMachineType</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">ns=1;s=SkillExecutionStateMachineType</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ExecutionState.CurrentState</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ExecutionState.AvailableStates</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ExecutionState.AvailableTransitions</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=SkillType.ExecutionState.LastTransition</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.CurrentState" BrowseName="0:CurrentState" ParentNodeId="ns=1;s=SkillType.ExecutionState" DataType="LocalizedText">
    <DisplayName>FiniteStateVariableType</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType.ExecutionState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2760</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillType.ExecutionState.CurrentState.Id</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillType.ExecutionState.CurrentState.Number</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:LocalizedText>
        <uax:Locale />
        <uax:Text>Idle</uax:Text>
      </uax:LocalizedText>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.CurrentState.Id" BrowseName="0:Id" ParentNodeId="ns=1;s=SkillType.ExecutionState.CurrentState" DataType="NodeId">
    <DisplayName>Id</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillType.ExecutionState.CurrentState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:NodeId>
        <uax:Identifier>ns=1;s=SkillExecutionStateMachineType.Idle</uax:Identifier>
      </uax:NodeId>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.CurrentState.Number" BrowseName="0:Number" ParentNodeId="ns=1;s=SkillType.ExecutionState.CurrentState" DataType="UInt32">
    <DisplayName>Number</DisplayName>
    <Description>Number</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillType.ExecutionState.CurrentState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>16</uax:UInt32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.AvailableStates" BrowseName="0:AvailableStates" ParentNodeId="ns=1;s=SkillType.ExecutionState" ValueRank="1" ArrayDimensions="0" DataType="NodeId">
    <DisplayName>AvailableStates</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType.ExecutionState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.AvailableTransitions" BrowseName="0:AvailableTransitions" ParentNodeId="ns=1;s=SkillType.ExecutionState" ValueRank="1" ArrayDimensions="0" DataType="NodeId">
    <DisplayName>AvailableTransitions</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType.ExecutionState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.LastTransition" BrowseName="0:LastTransition" ParentNodeId="ns=1;s=SkillType.ExecutionState" DataType="LocalizedText">
    <DisplayName>LastTransition</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType.ExecutionState</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=2767</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=SkillType.ExecutionState.LastTransition.Id</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.ExecutionState.LastTransition.Id" BrowseName="0:Id" ParentNodeId="ns=1;s=SkillType.ExecutionState.LastTransition" DataType="NodeId">
    <DisplayName>Id</DisplayName>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillType.ExecutionState.LastTransition</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.StateCur" BrowseName="1:StateCur" ParentNodeId="ns=1;s=SkillType" DataType="UInt32">
    <DisplayName>StateCur</DisplayName>
    <Description>StateCur</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>0</uax:UInt32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.CommandEn" BrowseName="1:CommandEn" ParentNodeId="ns=1;s=SkillType" DataType="UInt32">
    <DisplayName>CommandEn</DisplayName>
    <Description>CommandEn</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>0</uax:UInt32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.CommandOp" BrowseName="1:CommandOp" ParentNodeId="ns=1;s=SkillType" DataType="UInt32" AccessLevel="3" UserAccessLevel="3">
    <DisplayName>CommandOp</DisplayName>
    <Description>CommandOp</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:UInt32>0</uax:UInt32>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=SkillType.ParameterSet" BrowseName="1:ParameterSet" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>ParameterSet</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=SkillType.Preconditions" BrowseName="1:Preconditions" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Preconditions</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=SkillType.Invariants" BrowseName="1:Invariants" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Invariants</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=SkillType.Postconditions" BrowseName="1:Postconditions" ParentNodeId="ns=1;s=SkillType">
    <DisplayName>Postconditions</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=SkillType.Result" BrowseName="1:Result" ParentNodeId="ns=1;s=SkillType" DataType="String">
    <DisplayName>Result</DisplayName>
    <Description>Result</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String>None</uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.FailureReason" BrowseName="1:FailureReason" ParentNodeId="ns=1;s=SkillType" DataType="String">
    <DisplayName>FailureReason</DisplayName>
    <Description>FailureReason</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.LastRefusal" BrowseName="1:LastRefusal" ParentNodeId="ns=1;s=SkillType" DataType="String">
    <DisplayName>LastRefusal</DisplayName>
    <Description>LastRefusal</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.Priority" BrowseName="1:Priority" ParentNodeId="ns=1;s=SkillType" DataType="Int32">
    <DisplayName>Priority</DisplayName>
    <Description>Priority</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:Int32>0</uax:Int32>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=SkillType.Cost" BrowseName="1:Cost" ParentNodeId="ns=1;s=SkillType" DataType="Double">
    <DisplayName>Cost</DisplayName>
    <Description>Cost</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=SkillType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:Double>1.0</uax:Double>
    </Value>
  </UAVariable>
  <UAObjectType NodeId="ns=1;s=DeviceType" BrowseName="1:DeviceType">
    <DisplayName>DeviceType</DisplayName>
    <Description>DeviceType</Description>
    <References>
      <Reference ReferenceType="HasSubtype" IsForward="false">i=58</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.Identification</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.State</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.Conditions</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.Capabilities</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.Skills</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.Methods</Reference>
      <Reference ReferenceType="HasComponent">ns=1;s=DeviceType.LastRefusal</Reference>
    </References>
  </UAObjectType>
  <UAObject NodeId="ns=1;s=DeviceType.Identification" BrowseName="1:Identification" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>Identification</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=DeviceType.Identification.Manufacturer</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=DeviceType.Identification.Model</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=DeviceType.Identification.SerialNumber</Reference>
      <Reference ReferenceType="HasProperty">ns=1;s=DeviceType.Identification.SoftwareRevision</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=DeviceType.Identification.Manufacturer" BrowseName="1:Manufacturer" ParentNodeId="ns=1;s=DeviceType.Identification" DataType="String">
    <DisplayName>Manufacturer</DisplayName>
    <Description>Manufacturer</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=DeviceType.Identification</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=DeviceType.Identification.Model" BrowseName="1:Model" ParentNodeId="ns=1;s=DeviceType.Identification" DataType="String">
    <DisplayName>Model</DisplayName>
    <Description>Model</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=DeviceType.Identification</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=DeviceType.Identification.SerialNumber" BrowseName="1:SerialNumber" ParentNodeId="ns=1;s=DeviceType.Identification" DataType="String">
    <DisplayName>SerialNumber</DisplayName>
    <Description>SerialNumber</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=DeviceType.Identification</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAVariable NodeId="ns=1;s=DeviceType.Identification.SoftwareRevision" BrowseName="1:SoftwareRevision" ParentNodeId="ns=1;s=DeviceType.Identification" DataType="String">
    <DisplayName>SoftwareRevision</DisplayName>
    <Description>SoftwareRevision</Description>
    <References>
      <Reference ReferenceType="HasProperty" IsForward="false">ns=1;s=DeviceType.Identification</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=68</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
  <UAObject NodeId="ns=1;s=DeviceType.State" BrowseName="1:State" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>State</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=DeviceType.Conditions" BrowseName="1:Conditions" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>Conditions</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=DeviceType.Capabilities" BrowseName="1:Capabilities" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>Capabilities</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=DeviceType.Skills" BrowseName="1:Skills" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>Skills</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAObject NodeId="ns=1;s=DeviceType.Methods" BrowseName="1:Methods" ParentNodeId="ns=1;s=DeviceType">
    <DisplayName>Methods</DisplayName>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=61</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
  </UAObject>
  <UAVariable NodeId="ns=1;s=DeviceType.LastRefusal" BrowseName="1:LastRefusal" ParentNodeId="ns=1;s=DeviceType" DataType="String">
    <DisplayName>LastRefusal</DisplayName>
    <Description>LastRefusal</Description>
    <References>
      <Reference ReferenceType="HasComponent" IsForward="false">ns=1;s=DeviceType</Reference>
      <Reference ReferenceType="HasTypeDefinition">i=63</Reference>
      <Reference ReferenceType="HasModellingRule">i=78</Reference>
    </References>
    <Value>
      <uax:String> </uax:String>
    </Value>
  </UAVariable>
</UANodeSet>
