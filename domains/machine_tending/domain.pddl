(define (domain machine_tending)
(:requirements :strips :negative-preconditions :disjunctive-preconditions :universal-preconditions)
(:constants WRF)
(:predicates
(isAGripper ?a0)
(isAMachineDoor ?a0)
(isAMachineJaw ?a0)
(isAWorkpiece ?a0)
(isInRelativeOrientation_8 ?a0 ?a1)
(isInRelativeOrientation_24 ?a0 ?a1)
(isInRelativeOrientation_39 ?a0 ?a1)
(isInRelativeOrientation_54 ?a0 ?a1)
(isInRelativeOrientation_59 ?a0 ?a1)
(isInRelativeOrientation_64 ?a0 ?a1)
(isInRelativeOrientation_77 ?a0 ?a1)
(isInRelativeOrientation_78 ?a0 ?a1)
(isInRelativeOrientation_94 ?a0 ?a1)
(isInRelativePosition_0 ?a0 ?a1)
(isInRelativePosition_42 ?a0 ?a1)
(isInRelativePosition_46 ?a0 ?a1)
)
(:action reorient_p0_p6
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_39 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_59 ?n0 ?n1)
(not (isInRelativeOrientation_39 ?n0 ?n1))
)
)
(:action reorient_p6_p0
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_59 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_39 ?n0 ?n1)
(not (isInRelativeOrientation_59 ?n0 ?n1))
)
)
(:action reorient_p6_p2
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_59 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_54 ?n0 ?n1)
(not (isInRelativeOrientation_59 ?n0 ?n1))
)
)
(:action reorient_p2_p6
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_54 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_59 ?n0 ?n1)
(not (isInRelativeOrientation_54 ?n0 ?n1))
)
)
(:action reorient_p2_p0
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_54 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_39 ?n0 ?n1)
(not (isInRelativeOrientation_54 ?n0 ?n1))
)
)
(:action reorient_p8_p2
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_78 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_54 ?n0 ?n1)
(not (isInRelativeOrientation_78 ?n0 ?n1))
)
)
(:action reorient_p1_p8
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_77 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_78 ?n0 ?n1)
(not (isInRelativeOrientation_77 ?n0 ?n1))
)
)
(:action reorient_p6_p1
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_59 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_77 ?n0 ?n1)
(not (isInRelativeOrientation_59 ?n0 ?n1))
)
)
(:action reorient_p1_p3
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_77 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_24 ?n0 ?n1)
(not (isInRelativeOrientation_77 ?n0 ?n1))
)
)
(:action reorient_p3_p0
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_24 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_39 ?n0 ?n1)
(not (isInRelativeOrientation_24 ?n0 ?n1))
)
)
(:action reorient_p0_p4
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_39 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_8 ?n0 ?n1)
(not (isInRelativeOrientation_39 ?n0 ?n1))
)
)
(:action reorient_p4_p0
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_8 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_39 ?n0 ?n1)
(not (isInRelativeOrientation_8 ?n0 ?n1))
)
)
(:action reorient_p4_p2
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_8 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_54 ?n0 ?n1)
(not (isInRelativeOrientation_8 ?n0 ?n1))
)
)
(:action reorient_p0_p7
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_39 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_64 ?n0 ?n1)
(not (isInRelativeOrientation_39 ?n0 ?n1))
)
)
(:action reorient_p7_p0
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_64 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_39 ?n0 ?n1)
(not (isInRelativeOrientation_64 ?n0 ?n1))
)
)
(:action reorient_p7_p5
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_64 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_94 ?n0 ?n1)
(not (isInRelativeOrientation_64 ?n0 ?n1))
)
)
(:action reorient_p5_p7
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_94 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_64 ?n0 ?n1)
(not (isInRelativeOrientation_94 ?n0 ?n1))
)
)
(:action open_door
:parameters ( ?n0 )
:precondition (and
(isAMachineDoor ?n0)
(isInRelativePosition_42 WRF ?n0)
)
:effect (and
(isInRelativePosition_46 WRF ?n0)
(not (isInRelativePosition_42 WRF ?n0))
)
)
(:action close_door
:parameters ( ?n0 )
:precondition (and
(isAMachineDoor ?n0)
(isInRelativePosition_46 WRF ?n0)
)
:effect (and
(isInRelativePosition_42 WRF ?n0)
(not (isInRelativePosition_46 WRF ?n0))
)
)
(:action load
:parameters ( ?n0 ?n1 ?n2 ?n3 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isAMachineDoor ?n2)
(isAMachineJaw ?n3)
(isInRelativeOrientation_39 ?n0 ?n1)
(isInRelativePosition_46 WRF ?n2)
(forall (?x) (imply (isAWorkpiece ?x) (not (isInRelativePosition_0 ?n3 ?x))))
)
:effect (and
(isInRelativePosition_0 ?n2 ?n1)
(isInRelativePosition_0 ?n3 ?n1)
(not (isInRelativeOrientation_39 ?n0 ?n1))
)
)
)
