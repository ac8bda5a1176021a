# The macro-name contract: the names, in order, of every \newcommand that each of the paper's
# numbers files defines (the paper's values are held out; its names are facts). render-tex must
# write files with exactly these names; tests/test_render_contract.py checks it.
campaign_bridge_numbers.tex: [CAMPflatContBridge, CAMPflatContBridgeM, CAMPflatTrackIdsBridge, CAMPflatRangeRmseBridge,
  CAMPflatXrangeRmseBridge, CAMPflatDetGapMed, CAMPflatDetGapMax, CAMPflatCoastMaxS]
campaign_numbers.tex: [CAMPflatLos, CAMPflatRangeRmse, CAMPflatVelRmse, CAMPflatAzRmse, CAMPflatCoverage,
  CAMPflatSingleDet, CAMPflatSignAgree, CAMPflatMargin, CAMPflatDx, CAMPflatDy, CAMPflatCont, CAMPflatTrackIds,
  CAMPflatN, CAMPflatOspa, CAMPflatGospa, CAMPflatGospaLoc, CAMPflatGospaMiss, CAMPflatGospaFalse, CAMPflatNis,
  CAMPflatNisVerdict, CAMPflatNees, CAMPflatNeesVerdict, CAMPflatRangeR, CAMPflatVelR, CAMPflatAzR, CAMPflatCov,
  CAMPflatSgl, CAMPflatDxM, CAMPflatDyM, CAMPflatContM, CAMPnlosLos, CAMPnlosRangeR, CAMPnlosCov, CAMPnlosSgl,
  CAMPnlosDxM, CAMPnlosDyM, CAMPnlosContM, CAMPhlowDxM, CAMPhlowDyM, CAMPhlowContM, CAMPsigoldDxM, CAMPsigoldDyM,
  CAMPsigoldContM, CAMPloadRangeR, CAMPloadVelR, CAMPloadAzR, CAMPloadCov, CAMPloadSgl, CAMPidleN, CAMPidleRangeR,
  CAMPidleVelR, CAMPidleAzR, CAMPidleCov, CAMPidleSgl, CAMPlatpipe, CAMPlatpipeP, CAMPlatpipeQ, CAMPlatpipeM,
  CAMPlatpipeN, CAMPlattx, CAMPlattxP, CAMPlattxQ, CAMPlattxM, CAMPlattxN, CAMPlatqueue, CAMPlatqueueP,
  CAMPlatqueueQ, CAMPlatqueueM, CAMPlatqueueN, CAMPlatekf, CAMPlatekfP, CAMPlatekfQ, CAMPlatekfM, CAMPlatekfN,
  CAMPlatqRefTx, CAMPflatIdSwitch, CAMPflatIdSwitchPer, CAMPloadTput, CAMPloadMcs]
cfar_numbers.tex: [CAMPcfarCAPfa, CAMPcfarCAPdEmFour, CAMPcfarOSPfa, CAMPcfarOSPdEmFour, CAMPcfarGOPfa,
  CAMPcfarGOPdEmFour, CAMPcfarObsCpi]
detector_numbers.tex: [CAMPpdCpis, CAMPpdLevels, CAMPpdOpPd, CAMPpdOpSnr, CAMPpdRangeFar, CAMPpdRangeFarEdge,
  CAMPpdRangeFlat, CAMPpdRangeNear, CAMPpdRangeNearBin, CAMPpdRcsHi, CAMPpdRcsHiPd, CAMPpdRcsLo, CAMPpdRcsLoPd,
  CAMPpdRcsSpan, CAMPpdSeeds, CAMPpdSnrSpan, CAMPpfaAfter, CAMPpfaAlpha, CAMPpfaBefore, CAMPpfaCalDb,
  CAMPpfaCells, CAMPpfaN]
multistatic_campaign_numbers.tex: [MheightA, MposA, MhfinalA, MhfinalSDA, McontinuityA, MheightB, MposB,
  MhfinalB, MhfinalSDB, McontinuityB, MheightC, MheightSDC, MposC, MhfinalC, MhfinalSDC, McontinuityC,
  MScampaignN, MhbiasC, MpinRatio]
multistatic_numbers.tex: [MSheightTrue, MScanonMaxR, MSmaxR, MSliveSeeds, MSseeds, MSoffHeightRmse, MSoffHeightWeakGdop,
  MShybridPosRmse, MShybridHeightRmse, MShybridNees]
primary_accuracy.tex: [CAMPFlatPrimaryRmse]
speed_numbers.tex: [CAMPspdN, CAMPspdLo, CAMPspdHi, CAMPspdOpPd, CAMPspdMinPd, CAMPspdMinPdV, CAMPspdMaxPd]
upa_numbers.tex: [UPArows, UPAcols, UPAelems, UPAazAperture, UPAelAperture, UPAoffAzRmse, UPAoffElRmse,
  UPAoffHeightRmse, UPAoffPosRmse, UPAoffNees, UPAoffAzRmseT, UPAoffElRmseT, UPAcampN, UPAcampHeightRmse,
  UPAcampHeightSD, UPAcampPosRmse, UPAcampHfinalSD, UPAliveN, UPAliveAz, UPAliveAzSD, UPAliveEl, UPAliveElSD,
  UPAliveEndfireEl, UPAliveEndfireAz, UPAliveBroadsideEl, UPAliveBroadsideAz, UPAcohFloor, UPAulaAz, UPAclimbTrackRMSE,
  UPAclimbTrackCorr]
